// An H5Part frame read tile by tile (issue 14, point 2): the frame's arrays are never held whole.
// Opening reads the attributes and the particle count; validate() makes one pass over the
// arrays the stages use (positions, velocity, density, mass) in runs of kH5PartRunParticles,
// with validateFrame's checks and error text, and keeps the positions' bounds; then each tile
// (vdb/TiledSurface.h) asks particlesNear, which reads the positions again run by run and, of
// each run, the other arrays over the index range of the particles it keeps (one hyperslab a
// run and array), in ascending index order: a tile gets the same particles, in the same order,
// as from the frame read whole (vdb/TiledSurface.h tileFrame).
//
// The id and extra arrays are checked as the whole read checks them on opening (id: integer,
// one a particle) but not read: no stage uses them. Throws InputError like readH5PartFrame.
#pragma once

#include "core/TileParticleSource.h"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace aniso {

/// Particles a run of the reads holds at most (its buffers: 68 B a particle, ~8.5 MiB).
inline constexpr std::size_t kH5PartRunParticles = std::size_t(1) << 17;

class H5PartTileReader final : public TileParticleSource {
public:
    /// Opens step `frame` (as readH5PartFrame; none: Step#0, as readH5PartStep) of `path`: its
    /// attributes and datasets (their types and lengths checked as the whole read does).
    /// `runParticles`: the particles of a run of the reads (>= 1).
    H5PartTileReader(const std::string& path, std::optional<std::int64_t> frame,
                     std::size_t runParticles = kH5PartRunParticles);
    ~H5PartTileReader() override;

    /// Particles the step stores (before validate drops any).
    std::size_t storedParticles() const;
    /// The pass over the arrays (see the file comment): throws validateFrame's InputError for a
    /// non-finite value (`source` names the file in it) unless `dropInvalid`, which skips those
    /// particles from then on. Returns how many were dropped. Call once, before the tiles.
    std::size_t validate(const std::string& source, bool dropInvalid);

    const ParticleFrame& attributes() const override;
    std::size_t size() const override;
    bool hasVelocity() const override;
    const Vec3d& lowest() const override;
    const Vec3d& highest() const override;
    void forEachPositionRun(const std::function<void(const Vec3d*, std::size_t)>& visit) const override;
    ParticleFrame particlesNear(const std::function<bool(const Vec3d&)>& near) const override;
    double residentBytes() const override;
    double readBufferBytes() const override;
    bool readsFromFile() const override { return true; }

    struct Open;  ///< the open file and step (H5PartTileReader.cc)

private:
    std::unique_ptr<Open> mOpen;
};

}  // namespace aniso
