#include "io/UsdaWriter.h"

#include "io/AtomicFile.h"
#include "io/DecimalDigits.h"
#include "io/ShortestFloat.h"
#include "core/Errors.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <system_error>
#include <vector>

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
    /// An array of n items, `[a, b, ...]`, formatted in parallel blocks of items and appended in
    /// order: `write(p, i)` writes item i at p, at most `maxItemChars` characters with kItemRoom
    /// bytes of room past them, and returns the end of its text.
    template <class WriteItem>
    void parallelArray(std::size_t n, std::size_t maxItemChars, const WriteItem& write) {
        // Two blocks a thread at once (at most 16): on two threads at most 4 blocks' text, 1.7 MB
        // of tuples, beside the file's text (16 held 3 MiB more at the demo's peak).
        constexpr std::size_t kItemsPerBlock = 8192;
        const std::size_t blocksPerBatch =
            std::clamp<std::size_t>(2 * std::size_t(tbb::this_task_arena::max_concurrency()), 2, 16);
        const std::size_t blockCount = (n + kItemsPerBlock - 1) / kItemsPerBlock;
        const std::size_t blockChars = std::min(n, kItemsPerBlock) * (maxItemChars + 2) + kItemRoom;
        struct Block {
            std::unique_ptr<char[]> chars;
            std::size_t size = 0;
        };
        std::vector<Block> blocks(std::min(blockCount, blocksPerBatch));
        mText += '[';
        for (std::size_t first = 0; first < blockCount; first += blocksPerBatch) {
            const std::size_t batch = std::min(blocksPerBatch, blockCount - first);
            tbb::parallel_for(std::size_t(0), batch, [&](std::size_t b) {
                const std::size_t begin = (first + b) * kItemsPerBlock, end = std::min(n, begin + kItemsPerBlock);
                if (!blocks[b].chars) blocks[b].chars.reset(new char[blockChars]);
                char* const start = blocks[b].chars.get();
                char* p = start;
                for (std::size_t i = begin; i < end; ++i) {
                    if (i) p = put(p, ", ", 2);
                    p = write(p, i);
                }
                blocks[b].size = std::size_t(p - start);
            });
            for (std::size_t b = 0; b < batch; ++b) mText.append(blocks[b].chars.get(), blocks[b].size);
        }
        mText += ']';
    }

    /// Room past an item's text that the writers below may overwrite.
    static constexpr std::size_t kItemRoom = kShortestFloatRoom;
    static char* put(char* p, const char* text, std::size_t n) {
        std::memcpy(p, text, n);
        return p + n;
    }
    /// std::to_chars' text of v (writes up to max(digits, 8) bytes).
    static char* putNumber(char* p, std::uint32_t v) {
        const int digits = decimalDigitCount(v);
        writeDecimalDigits(p, v, digits);
        return p + digits;
    }
    /// number(x)'s text, the tuple's: "(x, y, z)".
    static char* putTuple(char* p, const Eigen::Vector3f& v) {
        *p++ = '(';
        p = writeShortestFloat(p, v[0]);
        p = put(p, ", ", 2);
        p = writeShortestFloat(p, v[1]);
        p = put(p, ", ", 2);
        p = writeShortestFloat(p, v[2]);
        *p++ = ')';
        return p;
    }
    static constexpr std::size_t kTupleChars = 3 * kShortestFloatMaxChars + 6;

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
    // The long arrays formatted in parallel (UsdaText::parallelArray): the same text as tuple()
    // and number() give (std::to_chars).
    const std::size_t triangles = mesh.triangles.size();
    t.attribute(2, "int[] faceVertexCounts", [&] { t.parallelArray(triangles, 1, [](char* p, std::size_t) {
        *p = '3';
        return p + 1;
    }); });
    t.attribute(2, "int[] faceVertexIndices", [&] {
        t.parallelArray(triangles, 3 * 10 + 4, [&](char* p, std::size_t i) {
            p = UsdaText::putNumber(p, mesh.triangles[i][0]);
            p = UsdaText::put(p, ", ", 2);
            p = UsdaText::putNumber(p, mesh.triangles[i][1]);
            p = UsdaText::put(p, ", ", 2);
            return UsdaText::putNumber(p, mesh.triangles[i][2]);
        });
    });
    const auto tuples = [&t, n](const std::vector<Eigen::Vector3f>& values) {
        t.parallelArray(n, UsdaText::kTupleChars, [&values](char* p, std::size_t i) { return UsdaText::putTuple(p, values[i]); });
    };
    if (mesh.normals.size() == n) {
        t.line(2, "normal3f[] normals (");
        t.line(3, "interpolation = \"vertex\"");
        t.line(2, ")");
        t.attribute(2, "normal3f[] normals", [&] { tuples(mesh.normals); });
    }
    t.attribute(2, "point3f[] points", [&] { tuples(mesh.vertices); });
    t.line(2, "uniform token subdivisionScheme = \"none\"");
    if (n > 0 && mesh.velocities.size() == n)
        t.attribute(2, "vector3f[] velocities", [&] { tuples(mesh.velocities); });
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
