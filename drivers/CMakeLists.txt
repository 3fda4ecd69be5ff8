# drivers: CAN ports and device codecs. Depends on Linux headers only.
swarm_folder_library(drivers
  SOURCES
    src/range_frame.cpp)
