#include "sph/SceneConfig.h"

#include "core/Errors.h"
#include "sph/Json.h"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace aniso::sph {

long long SceneConfig::lastFrame() const { return 1 + static_cast<long long>(std::floor(endTime * fps + 1e-9)); }

namespace {

struct Reader {
    const std::string& file;

    [[noreturn]] void fail(const std::string& key, const std::string& what) const {
        throw InputError(file + ": " + key + ": " + what);
    }
    void allowOnly(const JsonValue& obj, const std::string& where, std::set<std::string> allowed) const {
        for (const auto& kv : obj.object)
            if (!allowed.count(kv.first)) {
                std::string list;
                for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
                fail(where.empty() ? kv.first : where + "." + kv.first,
                     "unknown key (allowed: " + list + ")");
            }
    }
    const JsonValue& need(const JsonValue& obj, const std::string& where, const std::string& key) const {
        const JsonValue* v = obj.find(key);
        if (!v) fail(where.empty() ? key : where + "." + key, "missing required key");
        return *v;
    }
    double number(const JsonValue& v, const std::string& key) const {
        if (!v.isNumber()) fail(key, std::string("expected a number, got ") + jsonTypeName(v.type));
        return v.number;
    }
    double positive(const JsonValue& v, const std::string& key) const {
        const double d = number(v, key);
        if (!(d > 0)) fail(key, "must be positive, got " + fmt(d));
        return d;
    }
    double nonNegative(const JsonValue& v, const std::string& key) const {
        const double d = number(v, key);
        if (!(d >= 0)) fail(key, "must be zero or positive, got " + fmt(d));
        return d;
    }
    Vec3d vec3(const JsonValue& v, const std::string& key) const {
        if (!v.isArray() || v.array.size() != 3) fail(key, "expected an array of 3 numbers");
        Vec3d out;
        for (int k = 0; k < 3; ++k) out[k] = number(v.array[k], key + "[" + std::to_string(k) + "]");
        return out;
    }
    Box box(const JsonValue& v, const std::string& key, std::set<std::string> extra = {}) const {
        if (!v.isObject()) fail(key, std::string("expected an object with min and max, got ") + jsonTypeName(v.type));
        extra.insert("min");
        extra.insert("max");
        extra.insert("comment");
        allowOnly(v, key, extra);
        Box b;
        b.min = vec3(need(v, key, "min"), key + ".min");
        b.max = vec3(need(v, key, "max"), key + ".max");
        for (int k = 0; k < 3; ++k)
            if (!(b.max[k] > b.min[k])) fail(key, "max must exceed min on every axis (axis " + std::to_string(k) + ")");
        return b;
    }
    static std::string fmt(double d) {
        std::ostringstream o;
        o << d;
        return o.str();
    }
};

}  // namespace

SceneConfig parseScene(const std::string& text, const std::string& path) {
    const JsonValue root = parseJson(text, path);
    const Reader r{path};
    if (!root.isObject()) r.fail("(top level)", "expected an object");
    r.allowOnly(root, "",
                {"name", "description", "comment", "particle_radius", "rest_density", "speed_of_sound", "gamma",
                 "viscosity", "wall_friction", "gravity", "fps", "end_time", "cfl", "max_time_step", "container",
                 "fluid", "obstacles", "rigid_bodies"});
    SceneConfig s;
    s.path = path;
    const JsonValue& name = r.need(root, "", "name");
    if (!name.isString() || name.string.empty()) r.fail("name", "expected a non-empty string");
    // The name is a file name (default output cache/<name>.$F4.h5part): one plain component.
    const bool plain = name.string.size() <= 200 && name.string[0] != '.' &&
                       name.string.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                                     "0123456789_-.") == std::string::npos;
    if (!plain)
        r.fail("name", "'" + name.string + "' is not a plain file name (letters, digits, '_', '-', '.', not "
                       "starting with '.', at most 200 characters): it names the output files");
    s.name = name.string;
    if (const JsonValue* d = root.find("description")) {
        if (!d->isString()) r.fail("description", "expected a string");
        s.description = d->string;
    }
    if (const JsonValue* d = root.find("comment"); d && !d->isString()) r.fail("comment", "expected a string");
    s.particleRadius = r.positive(r.need(root, "", "particle_radius"), "particle_radius");
    if (const JsonValue* v = root.find("rest_density")) s.restDensity = r.positive(*v, "rest_density");
    s.speedOfSound = r.positive(r.need(root, "", "speed_of_sound"), "speed_of_sound");
    if (const JsonValue* v = root.find("gamma")) s.gamma = r.positive(*v, "gamma");
    s.viscosity = r.nonNegative(r.need(root, "", "viscosity"), "viscosity");
    if (const JsonValue* v = root.find("wall_friction")) s.wallFriction = r.nonNegative(*v, "wall_friction");
    s.gravity = r.vec3(r.need(root, "", "gravity"), "gravity");
    s.fps = r.positive(r.need(root, "", "fps"), "fps");
    s.endTime = r.positive(r.need(root, "", "end_time"), "end_time");
    if (const JsonValue* v = root.find("cfl")) {
        s.cfl = r.positive(*v, "cfl");
        if (s.cfl > 1) r.fail("cfl", "must be at most 1, got " + Reader::fmt(s.cfl));
    }
    if (const JsonValue* v = root.find("max_time_step")) s.maxTimeStep = r.positive(*v, "max_time_step");
    s.container = r.box(r.need(root, "", "container"), "container");

    const JsonValue& fluid = r.need(root, "", "fluid");
    if (!fluid.isArray() || fluid.array.empty()) r.fail("fluid", "expected a non-empty array of boxes");
    for (std::size_t i = 0; i < fluid.array.size(); ++i)
        s.fluid.push_back(r.box(fluid.array[i], "fluid[" + std::to_string(i) + "]"));
    if (const JsonValue* obs = root.find("obstacles")) {
        if (!obs->isArray()) r.fail("obstacles", "expected an array of boxes");
        for (std::size_t i = 0; i < obs->array.size(); ++i)
            s.obstacles.push_back(r.box(obs->array[i], "obstacles[" + std::to_string(i) + "]"));
    }
    if (const JsonValue* rb = root.find("rigid_bodies")) {
        if (!rb->isArray()) r.fail("rigid_bodies", "expected an array of boxes");
        for (std::size_t i = 0; i < rb->array.size(); ++i) {
            const std::string key = "rigid_bodies[" + std::to_string(i) + "]";
            const JsonValue& v = rb->array[i];
            RigidBoxConfig c;
            c.box = r.box(v, key, {"density", "velocity", "rotation_deg"});
            c.density = r.positive(r.need(v, key, "density"), key + ".density");
            if (const JsonValue* x = v.find("velocity")) c.velocity = r.vec3(*x, key + ".velocity");
            if (const JsonValue* x = v.find("rotation_deg")) c.rotationDeg = r.vec3(*x, key + ".rotation_deg");
            s.rigid.push_back(c);
        }
    }
    validateScene(s);
    return s;
}

void validateScene(const SceneConfig& s) {
    const Reader r{s.path};
    if (!(s.particleRadius > 0) || !std::isfinite(s.particleRadius))
        r.fail("particle_radius", "must be positive, got " + Reader::fmt(s.particleRadius));
    const double d = 2 * s.particleRadius;
    const Vec3d cs = s.container.size();
    if (cs.minCoeff() < 4 * d)
        r.fail("container", "smaller than 4 particle spacings (2 * particle_radius = " + Reader::fmt(d) + " m) on some axis");
    if (cs.maxCoeff() / d > 1e6) r.fail("particle_radius", "too small for the container (more than 1e6 spacings per axis)");
    for (std::size_t i = 0; i < s.fluid.size(); ++i) {
        const std::string key = "fluid[" + std::to_string(i) + "]";
        if (!s.container.contains(s.fluid[i])) r.fail(key, "fluid box lies (partly) outside the container");
        if (s.fluid[i].size().minCoeff() < d)
            r.fail(key, "thinner than one particle spacing (2 * particle_radius = " + Reader::fmt(d) + " m)");
    }
    for (std::size_t i = 0; i < s.obstacles.size(); ++i)
        if (!s.container.contains(s.obstacles[i]))
            r.fail("obstacles[" + std::to_string(i) + "]", "obstacle lies (partly) outside the container");
    for (std::size_t i = 0; i < s.rigid.size(); ++i) {
        const std::string key = "rigid_bodies[" + std::to_string(i) + "]";
        if (!s.container.contains(s.rigid[i].box)) r.fail(key, "rigid box lies (partly) outside the container");
        if (s.rigid[i].box.size().minCoeff() < 2 * d)
            r.fail(key, "thinner than two particle spacings (4 * particle_radius = " + Reader::fmt(2 * d) + " m)");
    }
    if (s.gravity.norm() > 1e4) r.fail("gravity", "magnitude above 1e4 m/s^2");
    // In double: end_time * fps may exceed any integer (lastFrame() would overflow).
    if (!(s.endTime * s.fps <= kMaxFrames))
        r.fail("end_time", Reader::fmt(s.endTime) + " s at " + Reader::fmt(s.fps) + " fps is " +
                               Reader::fmt(s.endTime * s.fps) + " frames, more than the limit of " +
                               Reader::fmt(kMaxFrames));
    // The sound condition dt <= cfl 2r / c: a huge c makes every frame take forever.
    const double stepsPerFrame = s.speedOfSound / (s.fps * s.cfl * d);
    if (!(stepsPerFrame <= kMaxStepsPerFrame))
        r.fail("speed_of_sound", Reader::fmt(s.speedOfSound) + " m/s needs " + Reader::fmt(stepsPerFrame) +
                                     " time steps per frame (dt <= cfl * 2 r / c), more than the limit of " +
                                     Reader::fmt(kMaxStepsPerFrame) + " (speed_of_sound <= " +
                                     Reader::fmt(kMaxStepsPerFrame * s.fps * s.cfl * d) + " m/s at this radius)");
}

SceneConfig loadScene(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path + ": cannot open the scene file");
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) throw InputError(path + ": cannot read the scene file");
    return parseScene(ss.str(), path);
}

}  // namespace aniso::sph
