robot: {id: 1, goal: [1, 2]}
dds: {enabled: false}
