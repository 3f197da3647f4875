// Legacy VTK reader (file format spec: "VTK File Formats", legacy section).
//   # vtk DataFile Version x.y \n title \n ASCII|BINARY \n DATASET <type> \n sections...
// Every section starts with a header line (keyword + parameters); its data follows on the next
// line(s): ASCII tokens, or raw big-endian values starting right after the header line's '\n'.
// The whole file is read into memory and every count is checked against the bytes that are
// left before anything is allocated for it.
#include "formats/ReaderArrays.h"
#include "formats/VtkLegacyReader.h"

#include "core/Errors.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <vector>

namespace aniso {
namespace {

using formats_internal::extraNameAllowed;
using formats_internal::idsFromDoubles;


constexpr std::size_t kMaxHeaderLine = 4096;

std::string upper(std::string s) {
    for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return s;
}
std::string lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && isSpace(line[i])) ++i;
        std::size_t j = i;
        while (j < line.size() && !isSpace(line[j])) ++j;
        if (j > i) out.push_back(line.substr(i, j - i));
        i = j;
    }
    return out;
}

// A VTK data type: bytes per value in BINARY files (0 = bit), integral or floating.
struct ValueType {
    std::string name;
    int bytes = 0;
    bool isSigned = true;
    bool integral = true;
};

bool lookupType(const std::string& raw, ValueType& t) {
    const std::string n = lower(raw);
    t.name = n;
    t.integral = true;
    t.isSigned = true;
    if (n == "bit") { t.bytes = 0; t.isSigned = false; }
    else if (n == "unsigned_char") { t.bytes = 1; t.isSigned = false; }
    else if (n == "char" || n == "signed_char") t.bytes = 1;
    else if (n == "unsigned_short") { t.bytes = 2; t.isSigned = false; }
    else if (n == "short") t.bytes = 2;
    else if (n == "unsigned_int") { t.bytes = 4; t.isSigned = false; }
    else if (n == "int") t.bytes = 4;
    else if (n == "unsigned_long" || n == "vtktypeuint64") { t.bytes = 8; t.isSigned = false; }
    else if (n == "long" || n == "vtktypeint64" || n == "vtkidtype") t.bytes = 8;
    else if (n == "float") { t.bytes = 4; t.integral = false; }
    else if (n == "double") { t.bytes = 8; t.integral = false; }
    else return false;
    return true;
}

// One per-point array found in POINT_DATA.
struct PointArray {
    std::string name;
    std::uint64_t components = 1;
    bool integral = false;
    std::vector<double> values;  // tuples * components, interleaved
};

class Parser {
public:
    Parser(const std::string& path, std::string bytes) : mPath(path), mData(std::move(bytes)) {}

    ParticleFrame parse();

private:
    [[noreturn]] void fail(const std::string& problem) const {
        throw InputError(mPath + ": " + problem);
    }
    std::size_t remaining() const { return mData.size() - mPos; }
    bool atEnd() const { return mPos >= mData.size(); }
    void skipSpace() { while (mPos < mData.size() && isSpace(mData[mPos])) ++mPos; }
    bool startsWith(const char* word) const {
        const std::size_t n = std::strlen(word);
        return remaining() >= n && mData.compare(mPos, n, word) == 0;
    }

    /// Consumes one line (through '\n' or to the end) and returns it without the line end.
    std::string readLine(const char* what) {
        const std::size_t eol = mData.find('\n', mPos);
        const std::size_t end = eol == std::string::npos ? mData.size() : eol;
        if (end - mPos > kMaxHeaderLine) fail(std::string("corrupt ") + what + " (line too long)");
        std::string line = mData.substr(mPos, end - mPos);
        mPos = eol == std::string::npos ? mData.size() : eol + 1;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        return line;
    }

    std::uint64_t parseCount(const std::string& text, const std::string& what) const {
        if (text.empty() || !std::all_of(text.begin(), text.end(),
                                         [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
            fail("bad count '" + text + "' in " + what);
        errno = 0;
        const unsigned long long v = std::strtoull(text.c_str(), nullptr, 10);
        if (errno == ERANGE || v > (std::uint64_t(1) << 48)) fail("count " + text + " too large in " + what);
        return v;
    }

    ValueType parseType(const std::string& text, const std::string& what) const {
        ValueType t;
        if (!lookupType(text, t)) fail("unsupported data type '" + text + "' in " + what);
        return t;
    }

    /// Reads `count` values of type `t`, calling sink(index, value). Checks the count against
    /// the bytes left before reading anything.
    template <class Sink>
    void readValues(const ValueType& t, std::uint64_t count, const std::string& what, Sink&& sink) {
        if (mBinary) {
            const std::uint64_t bytes = t.bytes == 0 ? (count + 7) / 8 : count * std::uint64_t(t.bytes);
            if (t.bytes != 0 && count > remaining() / std::uint64_t(t.bytes))
                fail("truncated: " + what + " announces " + std::to_string(count) + " values (" +
                     std::to_string(count * std::uint64_t(t.bytes)) + " bytes) but only " +
                     std::to_string(remaining()) + " bytes are left");
            if (bytes > remaining()) fail("truncated: " + what + " needs more bytes than are left");
            const auto* p = reinterpret_cast<const unsigned char*>(mData.data() + mPos);
            for (std::uint64_t i = 0; i < count; ++i) sink(i, decode(t, p, i));
            mPos += static_cast<std::size_t>(bytes);
        } else {
            // Each ASCII value takes at least one character and one separator.
            if (count > remaining() / 2 + 1)
                fail("truncated: " + what + " announces " + std::to_string(count) +
                     " values but only " + std::to_string(remaining()) + " bytes are left");
            for (std::uint64_t i = 0; i < count; ++i) {
                skipSpace();
                if (atEnd())
                    fail("truncated: " + what + ": file ends after " + std::to_string(i) + " of " +
                         std::to_string(count) + " values");
                std::size_t end = mPos;
                while (end < mData.size() && !isSpace(mData[end])) ++end;
                const std::string tok = mData.substr(mPos, end - mPos);
                char* stop = nullptr;
                const double v = std::strtod(tok.c_str(), &stop);
                if (stop == tok.c_str() || *stop != '\0')
                    fail(what + ": bad value '" + tok.substr(0, 40) + "' at value " + std::to_string(i) +
                         " of " + std::to_string(count));
                mPos = end;
                sink(i, v);
            }
        }
    }
    void skipValues(const ValueType& t, std::uint64_t count, const std::string& what) {
        readValues(t, count, what, [](std::uint64_t, double) {});
    }

    static double decode(const ValueType& t, const unsigned char* base, std::uint64_t i) {
        if (t.bytes == 0) return (base[i / 8] >> (7 - i % 8)) & 1;
        const unsigned char* p = base + i * std::uint64_t(t.bytes);
        std::uint64_t u = 0;
        for (int k = 0; k < t.bytes; ++k) u = (u << 8) | p[k];  // big-endian
        if (!t.integral) {
            if (t.bytes == 4) {
                const auto u32 = static_cast<std::uint32_t>(u);
                float f;
                std::memcpy(&f, &u32, 4);
                return f;
            }
            double d;
            std::memcpy(&d, &u, 8);
            return d;
        }
        if (!t.isSigned) return static_cast<double>(u);
        const int shift = 64 - 8 * t.bytes;  // sign-extend
        return static_cast<double>(static_cast<std::int64_t>(u << shift) >> shift);
    }

    void skipMetadata() {
        // METADATA ... ends at the first empty line (VTK >= 8.1 writers).
        readLine("METADATA");
        while (!atEnd()) {
            const std::string line = readLine("METADATA");
            if (split(line).empty()) break;
        }
    }

    void readCells(const std::vector<std::string>& tok, const std::string& kw);
    void readAttribute(const std::vector<std::string>& tok, const std::string& kw);
    void readField(const std::vector<std::string>& tok);
    void keepPointArray(PointArray&& a);

    enum class Context { Dataset, Points, Cells };

    std::string mPath;
    std::string mData;
    std::size_t mPos = 0;
    bool mBinary = false;
    double mVersion = 0;
    Context mContext = Context::Dataset;
    bool mHavePoints = false;
    bool mPointsDouble = false;
    std::uint64_t mNumPoints = 0;
    std::uint64_t mNumCells = 0;  // tuples in CELL_DATA
    std::vector<double> mXyz;
    std::vector<PointArray> mPointArrays;
    double mTime = std::numeric_limits<double>::quiet_NaN();
};

void Parser::readCells(const std::vector<std::string>& tok, const std::string& kw) {
    if (tok.size() < 3) fail(kw + " line needs two counts");
    const std::uint64_t a = parseCount(tok[1], kw), b = parseCount(tok[2], kw);
    // VTK 5.1 layout: "<kw> nOffsets nConn" then OFFSETS <type> / CONNECTIVITY <type> blocks.
    if (!mBinary) skipSpace();
    if (startsWith("OFFSETS")) {
        const auto o = split(readLine("OFFSETS"));
        if (o.size() < 2) fail(kw + ": OFFSETS line needs a type");
        skipValues(parseType(o[1], kw + " OFFSETS"), a, kw + " OFFSETS");
        skipSpace();
        if (!startsWith("CONNECTIVITY")) fail(kw + ": CONNECTIVITY block missing after OFFSETS");
        const auto c = split(readLine("CONNECTIVITY"));
        if (c.size() < 2) fail(kw + ": CONNECTIVITY line needs a type");
        skipValues(parseType(c[1], kw + " CONNECTIVITY"), b, kw + " CONNECTIVITY");
        return;
    }
    ValueType i32;
    lookupType("int", i32);
    skipValues(i32, b, kw);  // legacy: `b` ints (each cell: n, id1..idn)
}

void Parser::readAttribute(const std::vector<std::string>& tok, const std::string& kw) {
    const bool points = mContext == Context::Points;
    const std::uint64_t tuples = points ? mNumPoints : mNumCells;
    const std::string what = kw + (tok.size() > 1 ? " " + tok[1] : std::string());
    PointArray arr;
    arr.name = tok.size() > 1 ? tok[1] : std::string();
    ValueType type;
    if (kw == "SCALARS") {
        if (tok.size() < 3) fail("SCALARS line needs a name and a type");
        type = parseType(tok[2], what);
        arr.components = tok.size() > 3 ? parseCount(tok[3], what) : 1;
        if (arr.components < 1 || arr.components > 4) fail(what + ": bad component count");
        if (!mBinary) skipSpace();
        if (startsWith("LOOKUP_TABLE")) readLine("LOOKUP_TABLE");
    } else if (kw == "COLOR_SCALARS") {
        if (tok.size() < 3) fail("COLOR_SCALARS line needs a name and a count");
        lookupType(mBinary ? "unsigned_char" : "float", type);
        arr.components = parseCount(tok[2], what);
    } else if (kw == "VECTORS" || kw == "NORMALS") {
        if (tok.size() < 3) fail(kw + " line needs a name and a type");
        type = parseType(tok[2], what);
        arr.components = 3;
    } else if (kw == "TEXTURE_COORDINATES") {
        if (tok.size() < 4) fail(kw + " line needs a name, a dimension and a type");
        arr.components = parseCount(tok[2], what);
        type = parseType(tok[3], what);
    } else if (kw == "TENSORS" || kw == "TENSORS6") {
        if (tok.size() < 3) fail(kw + " line needs a name and a type");
        type = parseType(tok[2], what);
        arr.components = kw == "TENSORS" ? 9 : 6;
    } else {  // GLOBAL_IDS, PEDIGREE_IDS
        if (tok.size() < 3) fail(kw + " line needs a name and a type");
        type = parseType(tok[2], what);
        if (kw == "GLOBAL_IDS") arr.name = "global_ids";
    }
    if (arr.components > 0 && tuples > std::numeric_limits<std::uint64_t>::max() / arr.components)
        fail(what + ": count overflow");
    const std::uint64_t count = tuples * arr.components;
    const bool keep = points && type.bytes > 0 && (arr.components == 1 || arr.components == 3) &&
                      kw != "NORMALS" && kw != "COLOR_SCALARS" && kw != "PEDIGREE_IDS";
    if (!keep) {
        skipValues(type, count, what);
        return;
    }
    arr.integral = type.integral;
    // The count was checked against the remaining bytes inside readValues before any value is
    // stored, so this reserve is bounded by the file size.
    readValues(type, count, what, [&](std::uint64_t i, double v) {
        if (i == 0) arr.values.reserve(static_cast<std::size_t>(count));
        arr.values.push_back(v);
    });
    keepPointArray(std::move(arr));
}

void Parser::readField(const std::vector<std::string>& tok) {
    if (tok.size() < 3) fail("FIELD line needs a name and an array count");
    const std::uint64_t numArrays = parseCount(tok[2], "FIELD");
    for (std::uint64_t a = 0; a < numArrays; ++a) {
        skipSpace();
        if (atEnd()) fail("truncated: FIELD " + tok[1] + " ends after " + std::to_string(a) + " of " +
                          std::to_string(numArrays) + " arrays");
        const auto h = split(readLine("FIELD array header"));
        if (h.empty()) fail("empty FIELD array header");
        if (h[0] == "NULL_ARRAY") continue;
        if (h.size() < 4) fail("FIELD array '" + h[0] + "' header needs components, tuples and a type");
        PointArray arr;
        arr.name = h[0];
        const std::string what = "FIELD array '" + h[0] + "'";
        arr.components = parseCount(h[1], what);
        const std::uint64_t tuples = parseCount(h[2], what);
        const ValueType type = parseType(h[3], what);
        if (arr.components == 0 || tuples > std::numeric_limits<std::uint64_t>::max() / arr.components)
            fail(what + ": bad component count");
        const std::uint64_t count = arr.components * tuples;
        arr.integral = type.integral;
        const bool pointArray = mContext == Context::Points && tuples == mNumPoints && type.bytes > 0 &&
                                (arr.components == 1 || arr.components == 3);
        const bool timeValue = mContext == Context::Dataset && upper(arr.name) == "TIME" && count == 1;
        if (pointArray || timeValue) {
            readValues(type, count, what, [&](std::uint64_t i, double v) {
                if (i == 0) arr.values.reserve(static_cast<std::size_t>(count));
                arr.values.push_back(v);
            });
            if (timeValue) mTime = arr.values[0];
            else keepPointArray(std::move(arr));
        } else {
            skipValues(type, count, what);
        }
        skipSpace();
        if (startsWith("METADATA")) skipMetadata();
    }
}

void Parser::keepPointArray(PointArray&& a) {
    mPointArrays.push_back(std::move(a));
}

ParticleFrame Parser::parse() {
    // --- header: version line, title, ASCII|BINARY -------------------------------------------
    const std::string first = readLine("header");
    if (first.compare(0, 14, "# vtk DataFile") != 0) fail("not a legacy VTK file (no '# vtk DataFile' line)");
    {
        const std::size_t v = first.find("Version");
        if (v != std::string::npos) mVersion = std::atof(first.c_str() + v + 7);
    }
    if (atEnd()) fail("truncated: no title line");
    readLine("title");
    const auto fmt = split(readLine("format line"));
    if (fmt.empty()) fail("missing ASCII/BINARY line");
    const std::string f = upper(fmt[0]);
    if (f == "BINARY") mBinary = true;
    else if (f != "ASCII") fail("expected ASCII or BINARY, found '" + fmt[0].substr(0, 40) + "'");

    bool haveDataset = false;
    while (true) {
        skipSpace();
        if (atEnd()) break;
        const std::size_t lineStart = mPos;
        const auto tok = split(readLine("section header"));
        if (tok.empty()) continue;
        const std::string kw = upper(tok[0]);
        if (kw == "DATASET") {
            if (tok.size() < 2) fail("DATASET line needs a type");
            const std::string type = upper(tok[1]);
            if (type != "POLYDATA" && type != "UNSTRUCTURED_GRID")
                fail("DATASET " + tok[1] + " is not supported (only POLYDATA and UNSTRUCTURED_GRID)");
            haveDataset = true;
        } else if (kw == "POINTS") {
            if (!haveDataset) fail("POINTS before DATASET");
            if (mHavePoints) fail("second POINTS section");
            if (tok.size() < 3) fail("POINTS line needs a count and a type");
            mNumPoints = parseCount(tok[1], "POINTS");
            const ValueType type = parseType(tok[2], "POINTS");
            if (mNumPoints > std::numeric_limits<std::uint64_t>::max() / 3) fail("POINTS count overflow");
            readValues(type, mNumPoints * 3, "POINTS", [&](std::uint64_t i, double v) {
                if (i == 0) mXyz.reserve(static_cast<std::size_t>(mNumPoints * 3));
                mXyz.push_back(v);
            });
            mHavePoints = true;
            mPointsDouble = type.bytes == 8 && !type.integral;
        } else if (kw == "VERTICES" || kw == "LINES" || kw == "POLYGONS" || kw == "TRIANGLE_STRIPS" ||
                   kw == "CELLS") {
            readCells(tok, kw);
        } else if (kw == "CELL_TYPES") {
            if (tok.size() < 2) fail("CELL_TYPES line needs a count");
            ValueType i32;
            lookupType("int", i32);
            skipValues(i32, parseCount(tok[1], "CELL_TYPES"), "CELL_TYPES");
        } else if (kw == "POINT_DATA") {
            if (tok.size() < 2) fail("POINT_DATA line needs a count");
            const std::uint64_t n = parseCount(tok[1], "POINT_DATA");
            if (!mHavePoints) fail("POINT_DATA before POINTS");
            if (n != mNumPoints)
                fail("POINT_DATA announces " + std::to_string(n) + " values for " +
                     std::to_string(mNumPoints) + " points");
            mContext = Context::Points;
        } else if (kw == "CELL_DATA") {
            if (tok.size() < 2) fail("CELL_DATA line needs a count");
            mNumCells = parseCount(tok[1], "CELL_DATA");
            mContext = Context::Cells;
        } else if (kw == "SCALARS" || kw == "COLOR_SCALARS" || kw == "VECTORS" || kw == "NORMALS" ||
                   kw == "TEXTURE_COORDINATES" || kw == "TENSORS" || kw == "TENSORS6" ||
                   kw == "GLOBAL_IDS" || kw == "PEDIGREE_IDS") {
            if (mContext == Context::Dataset) fail(kw + " outside POINT_DATA / CELL_DATA");
            readAttribute(tok, kw);
        } else if (kw == "LOOKUP_TABLE") {  // a standalone table: size RGBA entries
            if (tok.size() < 3) fail("LOOKUP_TABLE line needs a name and a size");
            const std::uint64_t n = parseCount(tok[2], "LOOKUP_TABLE");
            ValueType t;
            lookupType(mBinary ? "unsigned_char" : "float", t);
            skipValues(t, n * 4, "LOOKUP_TABLE");
        } else if (kw == "FIELD") {
            readField(tok);
        } else if (kw == "METADATA") {
            mPos = lineStart;
            skipMetadata();
        } else {
            // Unknown section: its size cannot be known. Keep what was read if the points are
            // complete; otherwise the file is not something this reader understands.
            if (mHavePoints) break;
            fail("unknown section '" + tok[0].substr(0, 40) + "' before POINTS");
        }
    }
    if (!mHavePoints) fail("no POINTS section");

    ParticleFrame frame;
    frame.time = mTime;
    frame.position.resize(static_cast<std::size_t>(mNumPoints));
    for (std::size_t i = 0; i < frame.position.size(); ++i)
        frame.position[i] = Vec3d(mXyz[3 * i], mXyz[3 * i + 1], mXyz[3 * i + 2]);
    mXyz.clear();
    mXyz.shrink_to_fit();

    // --- per-point arrays by name; the first of each kind wins --------------------------------
    for (PointArray& a : mPointArrays) {
        const std::string key = lower(a.name);
        const std::size_t n = frame.position.size();
        if (a.components == 3 && frame.velocity.empty() &&
            (key == "velocity" || key == "vel" || key == "v" || key == "velocities")) {
            frame.velocity.resize(n);
            for (std::size_t i = 0; i < n; ++i)
                frame.velocity[i] = Vec3f(float(a.values[3 * i]), float(a.values[3 * i + 1]),
                                          float(a.values[3 * i + 2]));
        } else if (a.components != 1) {
            continue;  // other vectors are not kept
        } else if (frame.density.empty() && (key == "density" || key == "rho" || key == "densities")) {
            frame.density.assign(a.values.begin(), a.values.end());
        } else if (frame.mass.empty() && (key == "mass" || key == "m" || key == "masses")) {
            frame.mass.assign(a.values.begin(), a.values.end());
        } else if (frame.id.empty() && a.integral &&
                   (key == "id" || key == "ids" || key == "particle_id" || key == "global_ids")) {
            idsFromDoubles(a.values, frame.id);
        } else if (!frame.extra.count(a.name) && extraNameAllowed(a.name)) {
            frame.extra[a.name] = std::move(a.values);
        }
    }
    frame.position_is_double = mPointsDouble;
    return frame;
}

}  // namespace

ParticleFrame readVtkLegacy(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path + ": cannot open: " + std::strerror(errno));
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size < 0) throw InputError(path + ": cannot determine the file size");
    in.seekg(0, std::ios::beg);
    std::string bytes(static_cast<std::size_t>(size), '\0');
    if (size > 0 && !in.read(&bytes[0], size)) throw InputError(path + ": read error");
    if (bytes.empty()) throw InputError(path + ": empty file");
    return Parser(path, std::move(bytes)).parse();
}

}  // namespace aniso
