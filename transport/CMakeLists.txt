find_package(OpenSSL REQUIRED COMPONENTS Crypto)

# transport: DDS participants, topics, QoS, validation of received samples
# and the RT-safe hand-off. May use idl (generated) and core's plain types.
swarm_folder_library(transport
  SOURCES
    src/participant_qos.cpp
    src/rule_validation.cpp
    src/sample_conversion.cpp
    src/security_check.cpp
    src/swarm_node.cpp
  PUBLIC_LINKS swarm::idl swarm::core fastrtps
  PRIVATE_LINKS OpenSSL::Crypto)

# swarm_dds: echo a topic as JSON lines, list or watch the swarm's members.
# With no --profiles it reads the profiles file of this source tree
# (SWARM_DEFAULT_PROFILES_FILE below).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
add_executable(swarm_dds tools/swarm_dds.cpp)
target_compile_definitions(swarm_dds PRIVATE
  SWARM_DEFAULT_PROFILES_FILE="${CMAKE_CURRENT_SOURCE_DIR}/profiles/swarm_profiles.xml")
target_link_libraries(swarm_dds PRIVATE swarm::transport CLI11::CLI11 nlohmann_json::nlohmann_json
                                        swarm::warnings)
