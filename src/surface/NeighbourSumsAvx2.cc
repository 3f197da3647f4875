// SumsKernel.h compiled for AVX2 (this file alone is built with -mavx2; NeighbourSums.cc calls it
// only on a processor that has AVX2). Nothing but the kernel is compiled here: see SumsKernel.h.
#include "surface/SumsKernel.h"

#if !defined(__AVX2__)
#error "NeighbourSumsAvx2.cc must be compiled with -mavx2"
#endif

namespace aniso::sums {

Output sumAvx2(const Input& in) { return sumKernel<PackAvx2>(in); }

}  // namespace aniso::sums
