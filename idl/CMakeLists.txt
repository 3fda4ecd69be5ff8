# idl: the swarm's DDS message types. fastddsgen runs at build time into the
# build tree; consumers include <swarm/idl/swarm_messages.h> and
# <swarm/idl/swarm_messagesPubSubTypes.h>.
swarm_generate_idl(swarm_idl
  OUTPUT_SUBDIR swarm/idl
  IDL_FILES swarm_messages.idl)
add_library(swarm::idl ALIAS swarm_idl)
