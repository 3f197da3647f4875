// Readers of formats whose library aniso_formats does not link (OpenVDB points), registered at
// run time by the layer that links it. aniso_formats detects such a file by its content and
// dispatches to the registered reader; a program that registered none gets an InputError.
#pragma once

#include "core/ParticleFrame.h"
#include "formats/ParticleFileReader.h"

#include <string>

namespace aniso {

/// Reads one frame of `path` (detected as the format it was registered for). Throws InputError.
using ParticleReaderFunction = ParticleFrame (*)(const std::string& path, const ReadOptions& options);

/// Makes readParticleFile use `reader` for files of `format` (ParticleFormat::VdbPoints only:
/// the formats aniso_formats reads itself cannot be replaced; UsageError otherwise). Thread-safe;
/// call it once at start-up (vdb/VdbPointsReader.h: registerVdbPointsReader()).
void registerParticleReader(ParticleFormat format, ParticleReaderFunction reader);

/// The reader registered for `format`, or nullptr.
ParticleReaderFunction registeredParticleReader(ParticleFormat format);

}  // namespace aniso
