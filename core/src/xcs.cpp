// Explicit instantiations of the XCS engine for common shapes, so that the
// library build compiles (and warns about) the whole template.
#include "swarm/core/xcs.hpp"

namespace swarm::core {

template class Xcs<TernaryConditionStore<1, 1024>, 0>;
template class Xcs<TernaryConditionStore<2, 256>, 3>;

}  // namespace swarm::core
