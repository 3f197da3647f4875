#include "sph/FrameWriter.h"

#include "io/AtomicFile.h"
#include "core/Errors.h"
#include "core/FrameTime.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

namespace aniso::sph {

double frameTime(std::int64_t frame, double fps) { return frameToTime(frame, fps); }

ParticleFrame makeCacheFrame(WcsphSolver& solver, std::int64_t frame) {
    solver.updateDensities();
    const SceneConfig& s = solver.scene();
    ParticleFrame f;
    const std::size_t n = solver.fluidCount();
    f.position = solver.positions();
    f.id = solver.ids();
    f.velocity.resize(n);
    f.density.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        f.velocity[i] = solver.velocities()[i].cast<float>();
        f.density[i] = float(solver.densities()[i]);
    }
    f.particle_radius = s.particleRadius;
    f.rest_density = s.restDensity;
    f.time = solver.time();
    f.fps = s.fps;
    f.frame = frame;
    f.scene = s.name;
    f.position_is_double = false;
    return f;
}

void writeRigidBodies(const std::string& path, const WcsphSolver& solver, std::int64_t frame) {
    using Json = nlohmann::ordered_json;  // keys in the order written
    const auto v3 = [](const Vec3d& v) { return Json::array({v.x(), v.y(), v.z()}); };
    Json bodies = Json::array();
    const auto& all = solver.bodies();
    for (std::size_t i = 0; i < all.size(); ++i) {
        const RigidBody& b = all[i];
        Json o = Json::object();
        o["index"] = i;
        o["position"] = v3(b.position);
        o["orientation"] = Json::array({b.orientation.w(), b.orientation.x(), b.orientation.y(), b.orientation.z()});
        o["velocity"] = v3(b.velocity);
        o["angular_velocity"] = v3(b.omega);
        o["size"] = v3(2 * b.halfExtent);
        o["density"] = b.mass / (8 * b.halfExtent.prod());
        bodies.push_back(std::move(o));
    }
    Json doc = Json::object();
    doc["frame"] = frame, doc["time"] = solver.time(), doc["bodies"] = std::move(bodies);
    const std::string text = doc.dump(2) + "\n";  // doubles in the shortest text that reads back exactly
    AtomicFile file(path);
    file.write(text.data(), text.size());
    file.commit();
}

namespace {
void hashBytes(std::uint64_t& h, const void* data, std::size_t len) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < len; ++i) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
}
void hashD(std::uint64_t& h, double d) { hashBytes(h, &d, sizeof d); }
void hashV(std::uint64_t& h, const Vec3d& v) { for (int k = 0; k < 3; ++k) hashD(h, v[k]); }
void hashBox(std::uint64_t& h, const Box& b) { hashV(h, b.min); hashV(h, b.max); }

constexpr char kMagic[8] = {'A', 'S', 'P', 'H', 'C', 'K', 'P', '2'};  // 2: with a payload checksum
}  // namespace

std::uint64_t sceneFingerprint(const SceneConfig& s, const SolverOptions& o) {
    std::uint64_t h = 1469598103934665603ull;
    for (double d : {s.particleRadius, s.restDensity, s.speedOfSound, s.gamma, s.viscosity, s.wallFriction, s.fps,
                     s.cfl, s.maxTimeStep, double(o.resortInterval), o.skin})
        hashD(h, d);
    hashV(h, s.gravity);
    hashBox(h, s.container);
    for (const Box& b : s.fluid) hashBox(h, b);
    hashD(h, -1);
    for (const Box& b : s.obstacles) hashBox(h, b);
    hashD(h, -2);
    for (const auto& r : s.rigid) {
        hashBox(h, r.box);
        hashD(h, r.density);
        hashV(h, r.velocity);
        hashV(h, r.rotationDeg);
    }
    return h;
}

std::string defaultCheckpointPath(const std::string& pattern) {
    const std::size_t slash = pattern.find_last_of('/');
    const std::string dir = slash == std::string::npos ? std::string(".") : pattern.substr(0, slash);
    std::string name = slash == std::string::npos ? pattern : pattern.substr(slash + 1);
    for (char& ch : name)
        if (ch == '$' || ch == '#' || ch == '%') ch = '_';
    return dir + "/." + name + ".resume";
}

void writeCheckpoint(const std::string& path, const WcsphSolver& solver, std::int64_t frame, std::uint64_t fp) {
    // Layout: magic, payload, FNV-1a 64 of the payload, magic. readCheckpoint checks the sum
    // before it uses any byte, so a flipped bit or a cut file is "corrupt", never resumed.
    std::string payload;
    auto put = [&](const void* p, std::size_t n) { payload.append(static_cast<const char*>(p), n); };
    put(&fp, sizeof fp);
    put(&frame, sizeof frame);
    const double t = solver.time();
    const std::int64_t steps = solver.steps();
    put(&t, sizeof t);
    put(&steps, sizeof steps);
    const std::uint64_t n = solver.fluidCount();
    put(&n, sizeof n);
    put(solver.positions().data(), n * sizeof(Vec3d));
    put(solver.velocities().data(), n * sizeof(Vec3d));
    put(solver.ids().data(), n * sizeof(std::int64_t));
    const std::uint64_t nb = solver.bodies().size();
    put(&nb, sizeof nb);
    for (const RigidBody& b : solver.bodies()) {
        put(b.position.data(), 3 * sizeof(double));
        put(b.orientation.coeffs().data(), 4 * sizeof(double));
        put(b.velocity.data(), 3 * sizeof(double));
        put(b.omega.data(), 3 * sizeof(double));
    }
    std::uint64_t sum = 1469598103934665603ull;
    hashBytes(sum, payload.data(), payload.size());
    put(&sum, sizeof sum);
    ensureParentDirectory(path);
    AtomicFile file(path);
    {
        std::ofstream out(file.tempPath(), std::ios::binary | std::ios::trunc);
        if (!out) throw OutputError(path + ": cannot write the checkpoint (" + std::strerror(errno) + ")");
        out.write(kMagic, sizeof kMagic);
        out.write(payload.data(), std::streamsize(payload.size()));
        out.write(kMagic, sizeof kMagic);
        out.flush();
        if (!out) throw OutputError(path + ": cannot write the checkpoint (disk full?)");
    }
    file.commit();
}

std::int64_t readCheckpoint(const std::string& path, WcsphSolver& solver, std::uint64_t fp) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path + ": cannot open the checkpoint");
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw InputError(path + ": cannot read the checkpoint");
    const std::string corrupt = path + ": checkpoint is corrupt";
    const std::string again = "; run without --resume to start over";
    constexpr std::size_t kMark = sizeof kMagic, kSum = sizeof(std::uint64_t);
    if (bytes.size() >= kMark && bytes.compare(0, kMark - 1, kMagic, kMark - 1) == 0 && bytes[kMark - 1] != kMagic[kMark - 1])
        throw InputError(path + ": checkpoint of another aniso_sph version" + again);
    if (bytes.size() < kMark || bytes.compare(0, kMark, kMagic, kMark) != 0)
        throw InputError(corrupt + " (no aniso_sph start mark)" + again);
    if (bytes.size() < 2 * kMark + kSum || bytes.compare(bytes.size() - kMark, kMark, kMagic, kMark) != 0)
        throw InputError(corrupt + " (truncated: no end mark)" + again);
    // Everything between the marks but the sum is the payload; the sum is checked first.
    const std::size_t payloadSize = bytes.size() - 2 * kMark - kSum;
    std::uint64_t sum = 1469598103934665603ull, fileSum = 0;
    hashBytes(sum, bytes.data() + kMark, payloadSize);
    std::memcpy(&fileSum, bytes.data() + kMark + payloadSize, kSum);
    if (sum != fileSum) throw InputError(corrupt + " (checksum mismatch)" + again);
    std::size_t at = kMark;
    auto get = [&](void* p, std::size_t n) {
        if (n > kMark + payloadSize - at) throw InputError(corrupt + " (lengths do not match its size)" + again);
        std::memcpy(p, bytes.data() + at, n);
        at += n;
    };
    std::uint64_t fileFp = 0;
    get(&fileFp, sizeof fileFp);
    if (fileFp != fp)
        throw InputError(path + ": checkpoint was written for another scene or particle radius" + again);
    std::int64_t frame = 0, steps = 0;
    double t = 0;
    get(&frame, sizeof frame);
    get(&t, sizeof t);
    get(&steps, sizeof steps);
    std::uint64_t n = 0;
    get(&n, sizeof n);
    if (n != solver.fluidCount())
        throw InputError(path + ": checkpoint holds " + std::to_string(n) + " particles, the scene " +
                         std::to_string(solver.fluidCount()));
    const std::uint64_t nb = solver.bodies().size();
    if (payloadSize != 5 * 8 + n * (2 * sizeof(Vec3d) + sizeof(std::int64_t)) + 8 + nb * 13 * sizeof(double))
        throw InputError(corrupt + " (lengths do not match its size)" + again);
    get(solver.positions().data(), n * sizeof(Vec3d));
    get(solver.velocities().data(), n * sizeof(Vec3d));
    get(solver.ids().data(), n * sizeof(std::int64_t));
    std::uint64_t fileNb = 0;
    get(&fileNb, sizeof fileNb);
    if (fileNb != nb) throw InputError(path + ": checkpoint rigid body count differs from the scene");
    for (RigidBody& b : solver.bodies()) {
        get(b.position.data(), 3 * sizeof(double));
        get(b.orientation.coeffs().data(), 4 * sizeof(double));
        get(b.velocity.data(), 3 * sizeof(double));
        get(b.omega.data(), 3 * sizeof(double));
    }
    solver.setClock(t, steps);
    return frame;
}

}  // namespace aniso::sph
