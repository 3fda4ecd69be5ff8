# firmware_app configuration of a real robot: the reference for every key.
#   firmware_app --config /etc/swarm/robot.yaml
# Every section is optional except `robot` (robot.id and robot.goal are
# required); an absent key keeps the default given in its comment. Unknown
# keys are errors, so a misspelt key never falls back to a default silently.
# Relative paths are taken relative to this file's folder.

robot:
  id: 1                    # 1..256, required: the robot's id in the swarm (the DDS key)
  radius_m: 0.2            # (0, 10] m, default 0.2: ranges are measured from the rim
  goal: [4.0, 3.0]         # [x, y] in metres in the arena frame, required
  goal_radius_m: 0.3       # (0, 100] m, default 0.3: at the goal within this distance

can:
  port: socketcan:can0     # socketcan:IFACE or sim:NAME[?key=value&...], default socketcan:can0
  heartbeat_node: 1        # 1..127, default 1: this node's heartbeat id is 0x700 + node
  heartbeat_period_s: 0.1  # (0, 60] s, default 0.1

sensors:
  count: 8                 # 1..32, default 24: range sensors 0..count-1 (CAN ids 0x100..)
  max_range_m: 4.0         # (0, 60] m, default 5: reported for "no echo"; longer readings are cut
  stale_timeout_s: 0.2     # [0.001, 60] s, default 0.2: an older reading is stale
  pose_stale_timeout_s: 0.2  # [0.001, 60] s, default 0.2: an older pose is not valid
  # One angle per sensor (exactly `count`), degrees counter-clockwise from the
  # heading, each in [-180, 180]. Default: `count` sensors evenly spaced
  # counter-clockwise from 0 (straight ahead).
  angles_deg: [0, 45, 90, 135, 180, -135, -90, -45]

dds:
  enabled: true            # default true: share rules and the leader estimate over DDS
  domain: 0                # 0..232, default 0: the DDS domain id
  partition: swarm         # 1..64 characters, default swarm: the swarm's name (other swarms do not match)
  # Fast DDS XML profiles, required while enabled and must exist: here the
  # installed profiles (transport/profiles/swarm_profiles.xml of the repository).
  profiles_file: ../../transport/profiles/swarm_profiles.xml
  # A participant profile of that file, default swarm.participant:
  #   swarm.participant (UDPv4 multicast discovery and shared memory),
  #   swarm.participant.loopback (nothing leaves the machine),
  #   swarm.participant.udp (UDPv4 only, no shared memory).
  participant_profile: swarm.participant   # the robot's network
  discovery_server: ""     # "" (multicast discovery, the default) or IPV4-ADDRESS:PORT of a Fast DDS discovery server

control:
  rate_hz: 100             # [1, 10000] Hz and at least 1 / learner.decision_period_s, default 100: the control loop's rate
  clock: monotonic         # monotonic (a robot, the default) | sync (HIL lock-step: one step per SYNC frame)
  sync_timeout_s: 1.0      # (0, 60] s, default 1: clock sync only, no SYNC this long is a fault
  state_period_s: 0.1      # (0, 60] s, default 0.1: period of the swarm/state publication

learner:
  method: xcsgd            # xcsgd (XCS with gradient descent, the default) | xcs
  population_size: 2000    # 1..4094, default 2000: N, the bound on the micro-classifiers
  seed: 1                  # 0..2^64-1, default 1: the learner's random seed
  beta: 0.2                # (0, 1], default 0.2: learning rate
  gamma: 0.71              # [0, 1], default 0.71: discount
  alpha: 0.1               # (0, 1], default 0.1: accuracy fall-off
  epsilon0: 10.0           # > 0, default 10: error threshold (payoff units)
  nu: 5.0                  # > 0, default 5: accuracy exponent
  theta_ga: 25.0           # >= 0, default 25: GA threshold (mean time since the last GA)
  p_hash: 0.6              # [0, 1], default 0.6: probability of '#' when covering
  mu: 0.04                 # [0, 1], default 0.04: mutation probability
  p_initial: 500.0         # finite, default 500: prediction of a new classifier
  decision_period_s: 0.5   # (0, 60] s and at least 1 / control.rate_hz, default 0.5: time between decisions
  explore_start: 0.3       # [0, 1], default 0.3: exploration probability in the first episode
  explore_min: 0.02        # [0, 1], default 0.02: it never falls below this
  explore_decay: 0.97      # (0, 1], default 0.97: factor per episode
  swarm_fitness: false     # default false: gate the GA by the paper's eq. (16)
  shield: true             # default true: choose only among the safe motion primitives
  evade: true              # default true: evade readings that come closer (needs shield)
  guidance: map            # default map: steer by the way through the robot's own map; goal: the goal's bearing
  commit_motion: true      # evaluation: keep a motion the learner would reverse at the next decision (breaks limit cycles)
  stall_recovery: true     # evaluation, guidance map: no progress for 10 s, move towards the guidance point (breaks forward / back-off cycles)
  movers: false            # default false: track moving obstacles and robots, mask the motions that would meet one
  crossing_gate: false     # default false; needs movers and guidance map: learn the lanes of movers going to and fro, time crossing them
  evaluation: false        # default false: exploit only, no learning
  share_rules: true        # default true: publish good rules and take in the others'
  sharing:
    publish_period_s: 2.0      # (0, 3600] s, default 2: between two publications
    rules_per_publication: 4   # 1..16, default 4
    min_experience: 30         # 0..1000000000, default 30: a published rule's least experience
    max_error: 50.0            # [0, 1e9], default 50: a published rule's largest prediction error
    max_taken_per_decision: 4  # 1..1024, default 4: received rules taken in per decision
    fitness_scale: 0.1         # (0, 1], default 0.1: a received rule's fitness is scaled by this

persistence:
  # The learned population, saved atomically and loaded at start; "" (the
  # default) does not persist.
  population_file: /var/lib/swarm/robot-1.pop
  # The robot's map (its lasting walls and the lanes where things moved,
  # core/map_codec.hpp), saved with the population and loaded at start, so
  # that a restarted robot plans round what it saw before; "" (the default)
  # does not persist. Not the population's file.
  map_file: /var/lib/swarm/robot-1.swmap
  save_interval_s: 30      # [1, 86400] s, default 30

safety:
  max_speed_mps: 0.5       # (0, 5] m/s, default 0.5: |v|; also the navigator's top speed
  max_omega_radps: 2.0     # (0, 10] rad/s, default 2: |omega|; also the navigator's top turn rate
  max_acceleration_mps2: 1.0            # > 0, default 1
  max_angular_acceleration_radps2: 4.0  # > 0, default 4
  max_command_interval_s: 0.1  # (0, 10] s, default 0.1: a longer gap restarts the ramp from standstill
  resume_after_s: 0.5      # [0, 60] s, default 0.5: healthy this long after a fault before driving again
  min_range_m: 0.05        # [0, 10] m and below sensors.max_range_m, default 0 (off): closer is a safe stop
  boot_grace_s: 1.0        # [0, 600] s, default the longer stale timeout: idle, not a fault, until sensors and pose are first heard

realtime:
  lock_memory: true        # default true: mlockall(MCL_CURRENT | MCL_FUTURE)
  fifo_priority: 80        # 0..99, default 0: 0 = SCHED_OTHER, 1..99 = SCHED_FIFO at that priority
  cpu: 1                   # -1..1023, default -1 (any): the CPU the control thread is pinned to
  require: false           # default false: warn and fall back when not allowed; true: fail at start
