// What the processor this process runs on can execute, for the code paths chosen at run time
// (the rasteriser's rows, vdb/RowCode.h; the neighbour sums, surface/NeighbourSums.h).
#pragma once

namespace aniso {

/// True when this processor executes AVX2 instructions (asked once, then cached); false on
/// targets other than x86-64 and on compilers without the query.
bool cpuRunsAvx2();

}  // namespace aniso
