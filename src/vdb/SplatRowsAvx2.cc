// SplatRowKernels.h compiled for AVX2 (this file alone is built with -mavx2; SplatRows.cc calls
// it only on a processor that has AVX2). Nothing but the row kernels is compiled here.
#include "vdb/SplatRowKernels.h"

#if !defined(__AVX2__)
#error "SplatRowsAvx2.cc must be compiled with -mavx2"
#endif

namespace aniso::raster {

void addSphereRowsAvx2(const SphereRows& rows, float* buf) { addSphereRowsWith<RowAvx2>(rows, buf); }
void addKernelSlicesAvx2(const KernelSlices& slices, float* buf) { addKernelSlicesWith<RowAvx2>(slices, buf); }

}  // namespace aniso::raster
