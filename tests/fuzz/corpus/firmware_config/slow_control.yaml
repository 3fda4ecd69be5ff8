robot: {id: 9, goal: [0, 0]}
dds: {enabled: false}
control: {rate_hz: 2, clock: sync}
learner: {decision_period_s: 0.5}
