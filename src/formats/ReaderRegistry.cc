// The run-time registry of readers for formats aniso_formats does not link.
#include "formats/ReaderRegistry.h"

#include "core/Errors.h"

#include <atomic>

namespace aniso {
namespace {

std::atomic<ParticleReaderFunction> gVdbPointsReader{nullptr};

}  // namespace

void registerParticleReader(ParticleFormat format, ParticleReaderFunction reader) {
    if (format != ParticleFormat::VdbPoints)
        throw UsageError(std::string("no reader can be registered for ") + formatName(format) +
                         ": aniso_formats reads it itself");
    gVdbPointsReader.store(reader);
}

ParticleReaderFunction registeredParticleReader(ParticleFormat format) {
    return format == ParticleFormat::VdbPoints ? gVdbPointsReader.load() : nullptr;
}

}  // namespace aniso
