robot: {id: 65535, radius_m: 0.25, goal: [-3.5, 7], goal_radius_m: 0.4}
can: {port: "sim:bus?node=r1&drop=0.1", heartbeat_node: 127, heartbeat_period_s: 0.25}
sensors: {count: 4, max_range_m: 3.5, stale_timeout_s: 0.15, pose_stale_timeout_s: 0.3, angles_deg: [0, 90, 180, -90]}
dds: {enabled: false, domain: 232, partition: b, profiles_file: x.xml, participant_profile: p, discovery_server: "127.0.0.1:11811"}
control: {rate_hz: 250, clock: sync, sync_timeout_s: 2.5, state_period_s: 0.2}
learner: {method: xcs, population_size: 4094, seed: 18446744073709551615, beta: 0.15, gamma: 0.9, alpha: 0.2, epsilon0: 5, nu: 4, theta_ga: 30, p_hash: 0.5, mu: 0.02, p_initial: 100, decision_period_s: 0.25, explore_start: 0.4, explore_min: 0.05, explore_decay: 0.9, swarm_fitness: true, shield: false, evade: false, guidance: goal, commit_motion: false, evaluation: true, share_rules: false, sharing: {publish_period_s: 1.5, rules_per_publication: 16, min_experience: 10, max_error: 20, max_taken_per_decision: 2, fitness_scale: 0.5}}
persistence: {population_file: pops/robot.pop, save_interval_s: 60}
safety: {max_speed_mps: 1.5, max_omega_radps: 3, max_acceleration_mps2: 2, max_angular_acceleration_radps2: 5, max_command_interval_s: 0.2, resume_after_s: 1, min_range_m: 0.1}
realtime: {lock_memory: false, fifo_priority: 99, cpu: 3, require: true}
