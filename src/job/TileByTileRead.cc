#include "job/TileByTileRead.h"

#include "core/Errors.h"
#include "core/FileProblem.h"
#include "formats/ParticleFileReader.h"

#include <array>
#include <cmath>
#include <exception>

namespace aniso {

namespace {

std::optional<std::int64_t> frameOf(const MeshFrameJob& job) {
    if (job.frame && *job.frame != ParticleFrame::kNoFrame) return job.frame;
    return std::nullopt;
}

}  // namespace

std::unique_ptr<H5PartTileReader> openTileByTile(const MeshFrameJob& job, const SurfaceSettings& given,
                                                 const MeshFrameHooks& hooks) {
    const ReconstructOptions& options = hooks.reconstruct;
    const bool tiles = options.tiles != std::array<int, 3>{1, 1, 1};
    if (!tiles && !options.tileWhenOverMemory) return nullptr;
    if (!missingFileProblem(job.input).empty()) return nullptr;
    try {
        if (job.isolateHdf5Reads)
            readHdf5InChildFirst(job.input, [&] {
                if (detectParticleFormat(job.input) == ParticleFormat::H5Part) H5PartTileReader(job.input, frameOf(job));
            });
        if (detectParticleFormat(job.input) != ParticleFormat::H5Part) return nullptr;
        auto reader = std::make_unique<H5PartTileReader>(job.input, frameOf(job));
        if (reader->storedParticles() == 0) return nullptr;
        if (tiles) return reader;
        // A memory limit: tile by tile only when the frame whole may not fit (the bound the tile
        // choice starts with), with the settings meshFrame resolves.
        const ParticleFrame& a = reader->attributes();
        ResolvedSettings s = resolveSettings(given, a.particle_radius, a.particle_radius_stored);
        s.buildLevelSet = !job.vdbPath.empty();
        if (!std::isfinite(s.memoryLimitBytes) || !mayExceedMemoryWhole(reader->storedParticles(), s)) return nullptr;
        return reader;
    } catch (const std::exception&) {  // the whole read says what is wrong
        return nullptr;
    }
}

std::size_t validateTileByTile(H5PartTileReader& reader, const MeshFrameJob& job) {
    if (job.isolateHdf5Reads)
        readHdf5InChildFirst(job.input, [&] {
            H5PartTileReader child(job.input, frameOf(job));
            (void)child.validate(job.input, true);
        });
    return reader.validate(job.input, job.dropInvalid);
}

ParticleFrame boundingCornerFrame(const TileParticleSource& particles) {
    ParticleFrame f = frameAttributes(particles.attributes());
    if (!particles.empty()) f.position = {particles.lowest(), particles.highest()};
    return f;
}

}  // namespace aniso
