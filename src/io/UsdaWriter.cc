#include "io/UsdaWriter.h"

#include "io/AtomicFile.h"
#include "core/Errors.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace aniso {

namespace {

namespace fs = std::filesystem;

constexpr const char* kFirstLine = "#usda 1.0\n";
constexpr const char* kLastLine = "# end of stage\n";  // completeUsda's mark of a whole file

/// The .usda text of one layer, built in memory (numbers: the shortest text that reads back the same).
class UsdaText {
public:
    explicit UsdaText(const UsdFrameOptions& options) : mTime(options.timeCode) {}

    std::string& str() { return mText; }

    void number(double v) { append(v); }
    void number(float v) { append(v); }
    void number(std::uint32_t v) { append(v); }
    template <class Vec>
    void tuple(const Vec& v) {
        mText += '(';
        for (int a = 0; a < 3; ++a) {
            if (a) mText += ", ";
            number(v[a]);
        }
        mText += ')';
    }
    void line(int depth, const std::string& text) {
        mText.append(4 * depth, ' ');
        mText += text;
        mText += '\n';
    }
    /// `type name = value` or, with a time code, `type name.timeSamples = { t: value, }`;
    /// `value` appends the value's text.
    template <class WriteValue>
    void attribute(int depth, const std::string& declaration, WriteValue value) {
        mText.append(4 * depth, ' ');
        mText += declaration;
        if (!mTime) {
            mText += " = ";
            value();
            mText += '\n';
            return;
        }
        mText += ".timeSamples = {\n";
        mText.append(4 * (depth + 1), ' ');
        number(*mTime);
        mText += ": ";
        value();
        mText += ",\n";
        line(depth, "}");
    }
    /// An array of n tuples or numbers, `item(i)` appending element i.
    template <class WriteItem>
    void array(std::size_t n, WriteItem item) {
        mText += '[';
        for (std::size_t i = 0; i < n; ++i) {
            if (i) mText += ", ";
            item(i);
        }
        mText += ']';
    }

private:
    template <class T>
    void append(T v) {
        char buffer[32];
        mText.append(buffer, std::to_chars(buffer, buffer + sizeof buffer, v).ptr);
    }

    std::string mText;
    std::optional<double> mTime;
};

std::string quoted(const std::string& text) {
    std::string out = "\"";
    for (char c : text) {
        if (c == '"' || c == '\\') out += '\\';
        if (c == '\n') { out += "\\n"; continue; }
        out += c;
    }
    return out + '"';
}

/// An asset path as USD's text format writes it: @path@, or @@@path@@@ when it holds an '@'.
std::string assetText(const std::string& path, const std::string& file) {
    if (path.find("@@@") != std::string::npos)
        throw UsageError(file + ": the asset path " + path + " contains \"@@@\", which USD cannot quote");
    return path.find('@') == std::string::npos ? "@" + path + "@" : "@@@" + path + "@@@";
}

void writeHeader(UsdaText& t, const UsdFrameOptions& o) {
    auto metadata = [&](const char* name, double value) {
        t.str() += std::string("    ") + name + " = ";
        t.number(value);
        t.str() += '\n';
    };
    t.str() += kFirstLine;
    t.line(0, "(");
    t.line(1, "defaultPrim = \"Fluid\"");
    if (!o.doc.empty()) t.line(1, "doc = " + quoted(o.doc));
    if (o.timeCode) metadata("endTimeCode", *o.timeCode);
    if (std::isfinite(o.framesPerSecond)) metadata("framesPerSecond", o.framesPerSecond);
    metadata("metersPerUnit", o.metersPerUnit);
    if (o.timeCode) metadata("startTimeCode", *o.timeCode);
    if (std::isfinite(o.framesPerSecond)) metadata("timeCodesPerSecond", o.framesPerSecond);
    t.line(1, std::string("upAxis = \"") + o.upAxis + "\"");
    t.line(0, ")");
    t.line(0, "");
}

void writeMesh(UsdaText& t, const TriangleMesh& mesh) {
    const std::size_t n = mesh.vertices.size();
    t.line(1, "def Mesh \"mesh\"");
    t.line(1, "{");
    if (n > 0) {
        Eigen::Vector3f lo = mesh.vertices[0], hi = lo;
        for (const Eigen::Vector3f& v : mesh.vertices) {
            lo = lo.cwiseMin(v);
            hi = hi.cwiseMax(v);
        }
        t.attribute(2, "float3[] extent", [&] {
            t.str() += '[';
            t.tuple(lo);
            t.str() += ", ";
            t.tuple(hi);
            t.str() += ']';
        });
    }
    t.attribute(2, "int[] faceVertexCounts", [&] { t.array(mesh.triangles.size(), [&](std::size_t) { t.str() += '3'; }); });
    t.attribute(2, "int[] faceVertexIndices", [&] {
        t.array(mesh.triangles.size(), [&](std::size_t i) {
            for (int k = 0; k < 3; ++k) {
                if (k) t.str() += ", ";
                t.number(mesh.triangles[i][k]);
            }
        });
    });
    if (mesh.normals.size() == n) {
        t.line(2, "normal3f[] normals (");
        t.line(3, "interpolation = \"vertex\"");
        t.line(2, ")");
        t.attribute(2, "normal3f[] normals", [&] { t.array(n, [&](std::size_t i) { t.tuple(mesh.normals[i]); }); });
    }
    t.attribute(2, "point3f[] points", [&] { t.array(n, [&](std::size_t i) { t.tuple(mesh.vertices[i]); }); });
    t.line(2, "uniform token subdivisionScheme = \"none\"");
    if (n > 0 && mesh.velocities.size() == n)
        t.attribute(2, "vector3f[] velocities", [&] { t.array(n, [&](std::size_t i) { t.tuple(mesh.velocities[i]); }); });
    t.attribute(2, "double3 xformOp:translate", [&] { t.tuple(mesh.origin); });
    t.line(2, "uniform token[] xformOpOrder = [\"xformOp:translate\"]");
    t.line(1, "}");
}

void writeVolume(UsdaText& t, const UsdFrameOptions& o, const std::string& path) {
    t.line(0, "");
    t.line(1, "def Volume \"volume\"");
    t.line(1, "{");
    for (const UsdVolumeField& f : o.fields)
        t.line(2, "custom rel field:" + f.name + " = </Fluid/volume/" + f.name + ">");
    for (const UsdVolumeField& f : o.fields) {
        t.line(0, "");
        t.line(2, "def OpenVDBAsset " + quoted(f.name));
        t.line(2, "{");
        if (!f.fieldClass.empty()) t.line(3, "token fieldClass = " + quoted(f.fieldClass));
        t.line(3, "token fieldDataType = " + quoted(f.dataType));
        t.line(3, "token fieldName = " + quoted(f.name));
        t.attribute(3, "asset filePath", [&] { t.str() += assetText(o.vdbAssetPath, path); });
        if (!f.roleHint.empty()) t.line(3, "token vectorDataRoleHint = " + quoted(f.roleHint));
        t.line(2, "}");
    }
    t.line(1, "}");
}

/// A grid or prim name USD accepts: an identifier.
bool isIdentifier(const std::string& name) {
    if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) return false;
    for (char c : name)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
    return true;
}

}  // namespace

void writeUsda(const TriangleMesh& mesh, const std::string& path, const UsdFrameOptions& options) {
    if (options.upAxis != 'Y' && options.upAxis != 'Z')
        throw UsageError(path + ": USD up axis '" + std::string(1, options.upAxis) + "': must be Y or Z");
    if (!(options.metersPerUnit > 0) || !std::isfinite(options.metersPerUnit))
        throw UsageError(path + ": USD metersPerUnit must be > 0");
    for (const UsdVolumeField& f : options.fields)
        if (!isIdentifier(f.name)) throw UsageError(path + ": grid name '" + f.name + "' is not a USD prim name");
    UsdaText t(options);
    // About 40 characters a vertex tuple (points, normals, velocities) and 20 a triangle.
    t.str().reserve(4096 + 120 * mesh.vertices.size() + 24 * mesh.triangles.size());
    writeHeader(t, options);
    t.line(0, "def Xform \"Fluid\"");
    t.line(0, "{");
    writeMesh(t, mesh);
    if (!options.vdbAssetPath.empty() && !options.fields.empty()) writeVolume(t, options, path);
    t.line(0, "}");
    t.str() += kLastLine;

    ensureParentDirectory(path);
    AtomicFile out(path);
    out.write(t.str().data(), t.str().size());  // all of it, or OutputError (disk full, file size limit)
    out.commit();
}

std::string usdAssetPath(const std::string& layerPath, const std::string& target) {
    std::error_code ec;
    const fs::path absoluteTarget = fs::absolute(target, ec).lexically_normal();
    if (ec) return target;
    if (isWrittenInPlace(layerPath)) return absoluteTarget.generic_string();
    const fs::path folder = fs::absolute(layerPath, ec).lexically_normal().parent_path();
    const fs::path relative = absoluteTarget.lexically_relative(folder);
    if (ec || relative.empty()) return absoluteTarget.generic_string();
    const std::string text = relative.generic_string();
    return text.rfind("../", 0) == 0 ? text : "./" + text;
}

bool completeUsda(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    const std::string first(kFirstLine), last(kLastLine);
    std::string head(first.size(), '\0');
    if (!in.read(head.data(), head.size()) || head != first) return false;
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size < std::streamoff(first.size() + last.size())) return false;
    std::string tail(last.size(), '\0');
    in.seekg(size - std::streamoff(last.size()));
    return bool(in.read(tail.data(), tail.size())) && tail == last;
}

}  // namespace aniso
