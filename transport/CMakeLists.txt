# transport: DDS participants, topics, QoS, validation of received samples
# and the RT-safe hand-off. May use idl (generated) and core's plain types.
swarm_folder_library(transport
  SOURCES
    src/participant_qos.cpp
    src/rule_validation.cpp
    src/sample_conversion.cpp
    src/swarm_node.cpp
  PUBLIC_LINKS swarm::idl swarm::core fastrtps)
