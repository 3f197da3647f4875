// Where a tiled frame's particles come from (vdb/TiledSurface.h): what the tiles need of the
// whole frame (its bounds, passes over its positions) and, per tile, the particles near it.
// Two sources: a frame in memory (FrameParticles, below) and an H5Part cache read tile by tile
// (cache/H5PartTileReader.h), which never holds the frame's arrays whole.
#pragma once

#include "core/ParticleFrame.h"

#include <cstddef>
#include <functional>

namespace aniso {

class TileParticleSource {
public:
    virtual ~TileParticleSource() = default;

    /// The frame's attributes (radius, time, fps, frame number, position_is_double); its arrays
    /// are read through the calls below only (a frame read tile by tile has none here).
    virtual const ParticleFrame& attributes() const = 0;
    /// The frame's (valid) particles.
    virtual std::size_t size() const = 0;
    bool empty() const { return size() == 0; }
    /// Whether the frame has one velocity a particle.
    virtual bool hasVelocity() const = 0;
    /// The smallest and the largest coordinate of the positions per axis, world units (size() > 0).
    virtual const Vec3d& lowest() const = 0;
    virtual const Vec3d& highest() const = 0;
    /// Calls visit(positions, count) for consecutive runs of the positions, in the frame's order,
    /// all of them once.
    virtual void forEachPositionRun(const std::function<void(const Vec3d* positions, std::size_t count)>& visit) const = 0;
    /// The particles whose position `near` accepts, in the frame's order: positions, velocity,
    /// density and mass (not id nor extra arrays: the stages do not read them), with the frame's
    /// attributes.
    virtual ParticleFrame particlesNear(const std::function<bool(const Vec3d&)>& near) const = 0;
    /// Bytes the source holds of the frame while the tiles run (a frame in memory: its arrays).
    virtual double residentBytes() const = 0;
    /// Bytes a call of particlesNear or forEachPositionRun holds beyond its result (read buffers).
    virtual double readBufferBytes() const = 0;
    /// Whether particlesNear reads the particles from a file (false: copies them from memory).
    virtual bool readsFromFile() const = 0;
};

/// A frame in memory as a TileParticleSource (not owned: it must outlive the source).
class FrameParticles final : public TileParticleSource {
public:
    explicit FrameParticles(const ParticleFrame& frame);
    const ParticleFrame& attributes() const override { return mFrame; }
    std::size_t size() const override { return mFrame.size(); }
    bool hasVelocity() const override { return mFrame.velocity.size() == mFrame.size(); }
    const Vec3d& lowest() const override { return mLowest; }
    const Vec3d& highest() const override { return mHighest; }
    void forEachPositionRun(const std::function<void(const Vec3d*, std::size_t)>& visit) const override;
    ParticleFrame particlesNear(const std::function<bool(const Vec3d&)>& near) const override;
    double residentBytes() const override;
    double readBufferBytes() const override { return 0; }
    bool readsFromFile() const override { return false; }

private:
    const ParticleFrame& mFrame;
    Vec3d mLowest, mHighest;
};

/// `frame`'s attributes without its particles (what a TileParticleSource's attributes hold).
ParticleFrame frameAttributes(const ParticleFrame& frame);

}  // namespace aniso
