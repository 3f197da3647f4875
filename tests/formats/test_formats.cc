// Tests of aniso_formats: real external files, round trips of files written here, the PySPH
// radius rule, and malformed input (always InputError naming the file, never a crash).
#include "cache/H5PartCache.h"
#include "core/Errors.h"
#include "formats/BgeoReader.h"
#include "formats/ParticleFileReader.h"
#include "formats/ReaderRegistry.h"
#include "formats/PySphReader.h"
#include "formats/VtkLegacyReader.h"

#include <Eigen/Geometry>
#include <H5Cpp.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

using namespace aniso;
namespace fs = std::filesystem;

namespace {

const std::string kExternal = std::string(ANISO_TEST_DATA_DIR) + "/external";

// A fresh scratch folder per test program run.
const fs::path& scratch() {
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("aniso_test_formats_" + std::to_string(::getpid()));
        fs::create_directories(d);
        return d;
    }();
    return dir;
}
std::string scratchFile(const std::string& name) { return (scratch() / name).string(); }

// Removes the scratch folder when the program ends.
struct ScratchCleanup : ::testing::Environment {
    void TearDown() override {
        std::error_code ec;
        fs::remove_all(scratch(), ec);
    }
};
[[maybe_unused]] ::testing::Environment* const kCleanup = ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

std::string readBytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}
void writeBytes(const std::string& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}
std::string gunzip(const std::string& path) {
    gzFile gz = gzopen(path.c_str(), "rb");
    std::string out;
    char buf[65536];
    int n;
    while ((n = gzread(gz, buf, sizeof buf)) > 0) out.append(buf, static_cast<std::size_t>(n));
    gzclose(gz);
    return out;
}

// Big-endian encoders for the binary writers below.
void be32(std::string& s, std::uint32_t u) {
    for (int k = 3; k >= 0; --k) s.push_back(static_cast<char>((u >> (8 * k)) & 0xff));
}
void be64(std::string& s, std::uint64_t u) {
    for (int k = 7; k >= 0; --k) s.push_back(static_cast<char>((u >> (8 * k)) & 0xff));
}
void be16(std::string& s, std::uint16_t u) {
    s.push_back(static_cast<char>(u >> 8));
    s.push_back(static_cast<char>(u & 0xff));
}
void beF(std::string& s, float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    be32(s, u);
}
void beD(std::string& s, double d) {
    std::uint64_t u;
    std::memcpy(&u, &d, 8);
    be64(s, u);
}

// Expects InputError whose message names `path`.
template <class F>
void expectInputError(F&& f, const std::string& path, const std::string& fragment = {}) {
    try {
        f();
        ADD_FAILURE() << "no InputError for " << path;
    } catch (const InputError& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find(path), std::string::npos) << "message does not name the file: " << msg;
        if (!fragment.empty()) {
            EXPECT_NE(msg.find(fragment), std::string::npos) << msg;
        }
    }
}

// A small particle set with every optional array, for the round trips.
ParticleFrame sampleFrame(std::size_t n) {
    ParticleFrame f;
    for (std::size_t i = 0; i < n; ++i) {
        f.position.emplace_back(0.05 * double(i % 7), 0.05 * double((i / 7) % 5), 0.05 * double(i / 35) - 1.5);
        f.velocity.emplace_back(float(i) * 0.25f, -1.0f, 2.5f);
        f.density.push_back(1000.0f + float(i));
        f.mass.push_back(0.125f);
        f.id.push_back(static_cast<std::int64_t>(1000 + i));
    }
    return f;
}

// ---- legacy VTK writer (test side) --------------------------------------------------------------

std::string vtkFile(const ParticleFrame& f, bool binary, bool polydata) {
    const std::size_t n = f.size();
    std::ostringstream h;
    std::string s = "# vtk DataFile Version 4.1\ntest particles\n";
    s += binary ? "BINARY\n" : "ASCII\n";
    s += polydata ? "DATASET POLYDATA\n" : "DATASET UNSTRUCTURED_GRID\n";
    s += "FIELD FieldData 1\nTIME 1 1 double\n";
    if (binary) {
        beD(s, 2.5);
        s += "\n";
    } else {
        s += "2.5\n";
    }
    s += "POINTS " + std::to_string(n) + " double\n";
    char buf[128];
    for (const Vec3d& p : f.position) {
        if (binary) { beD(s, p.x()); beD(s, p.y()); beD(s, p.z()); }
        else { std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", p.x(), p.y(), p.z()); s += buf; }
    }
    if (binary) s += "\n";
    if (!binary) s += "METADATA\nINFORMATION 0\n\n";
    // one vertex cell per point
    s += std::string(polydata ? "VERTICES " : "CELLS ") + std::to_string(n) + " " + std::to_string(2 * n) + "\n";
    for (std::size_t i = 0; i < n; ++i) {
        if (binary) { be32(s, 1); be32(s, std::uint32_t(i)); }
        else s += "1 " + std::to_string(i) + "\n";
    }
    if (binary) s += "\n";
    if (!polydata) {
        s += "CELL_TYPES " + std::to_string(n) + "\n";
        for (std::size_t i = 0; i < n; ++i) {
            if (binary) be32(s, 1); else s += "1\n";
        }
        if (binary) s += "\n";
    }
    s += "POINT_DATA " + std::to_string(n) + "\n";
    s += "SCALARS density float 1\nLOOKUP_TABLE default\n";
    for (float d : f.density) {
        if (binary) beF(s, d); else { std::snprintf(buf, sizeof buf, "%.9g\n", d); s += buf; }
    }
    if (binary) s += "\n";
    s += "NORMALS nrm float\n";  // skipped by the reader
    for (std::size_t i = 0; i < 3 * n; ++i) {
        if (binary) beF(s, 0.f); else s += "0 ";
    }
    s += "\n";
    s += "VECTORS velocity float\n";
    for (const Vec3f& v : f.velocity) {
        if (binary) { beF(s, v.x()); beF(s, v.y()); beF(s, v.z()); }
        else { std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", v.x(), v.y(), v.z()); s += buf; }
    }
    if (binary) s += "\n";
    s += "FIELD FieldData 3\n";
    s += "id 1 " + std::to_string(n) + " vtktypeint64\n";
    for (std::int64_t id : f.id) {
        if (binary) be64(s, std::uint64_t(id)); else s += std::to_string(id) + "\n";
    }
    if (binary) s += "\n";
    s += "mass 1 " + std::to_string(n) + " float\n";
    for (float m : f.mass) {
        if (binary) beF(s, m); else { std::snprintf(buf, sizeof buf, "%.9g\n", m); s += buf; }
    }
    if (binary) s += "\n";
    s += "temperature 1 " + std::to_string(n) + " unsigned_short\n";
    for (std::size_t i = 0; i < n; ++i) {
        if (binary) be16(s, std::uint16_t(300 + i)); else s += std::to_string(300 + i) + "\n";
    }
    if (binary) s += "\n";
    s += "CELL_DATA " + std::to_string(n) + "\nSCALARS cellval int 1\nLOOKUP_TABLE default\n";
    for (std::size_t i = 0; i < n; ++i) {
        if (binary) be32(s, 7); else s += "7\n";
    }
    return s;
}

// ---- classic BGEO writer (test side), layout as partio writes it --------------------------------

/// Writes `bytes` gzip-compressed (with zlib's CRC-32 and length trailer) to `path`.
void writeGzip(const std::string& path, const std::string& bytes) {
    gzFile gz = gzopen(path.c_str(), "wb");
    ASSERT_TRUE(gz);
    gzwrite(gz, bytes.data(), unsigned(bytes.size()));
    gzclose(gz);
}

std::string bgeoFile(const ParticleFrame& f, std::int32_t announcedPoints = -1) {
    const std::int32_t n = announcedPoints >= 0 ? announcedPoints : std::int32_t(f.size());
    std::string s = "Bgeo";
    s += 'V';
    be32(s, 5);
    be32(s, std::uint32_t(n));  // nPoints
    be32(s, 0);                 // nPrims
    be32(s, 0);                 // nPointGroups
    be32(s, 0);                 // nPrimGroups
    be32(s, 5);                 // nPointAttrib
    be32(s, 0);                 // nVertexAttrib
    be32(s, 0);                 // nPrimAttrib
    be32(s, 0);                 // nDetailAttrib
    auto def = [&](const std::string& name, std::uint16_t size, std::uint32_t type) {
        be16(s, std::uint16_t(name.size()));
        s += name;
        be16(s, size);
        be32(s, type);
        if (type != 4) for (int k = 0; k < size; ++k) be32(s, 0);
    };
    def("id", 1, 1);
    def("density", 1, 0);
    def("v", 3, 5);
    def("temperature", 1, 0);
    def("material", 1, 4);  // indexed string with two entries
    be32(s, 2);
    be16(s, 5); s += "water";
    be16(s, 4); s += "foam";
    for (std::size_t i = 0; i < f.size(); ++i) {
        const Vec3d& p = f.position[i];
        beF(s, float(p.x())); beF(s, float(p.y())); beF(s, float(p.z())); beF(s, 1.0f);
        be32(s, std::uint32_t(f.id[i]));
        beF(s, f.density[i]);
        beF(s, f.velocity[i].x()); beF(s, f.velocity[i].y()); beF(s, f.velocity[i].z());
        beF(s, 280.0f + float(i));
        be32(s, std::uint32_t(i % 2));
    }
    return s;
}

void expectFramesMatch(const ParticleFrame& a, const ParticleFrame& b, double posTol) {
    ASSERT_EQ(a.size(), b.size());
    ASSERT_EQ(a.velocity.size(), b.velocity.size());
    ASSERT_EQ(a.density.size(), b.density.size());
    ASSERT_EQ(a.id.size(), b.id.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_NEAR((a.position[i] - b.position[i]).norm(), 0.0, posTol) << i;
        if (!a.velocity.empty()) {
            EXPECT_FLOAT_EQ((a.velocity[i] - b.velocity[i]).norm(), 0.0f) << i;
        }
        if (!a.density.empty()) {
            EXPECT_FLOAT_EQ(a.density[i], b.density[i]) << i;
        }
        if (!a.id.empty()) {
            EXPECT_EQ(a.id[i], b.id[i]) << i;
        }
    }
}

}  // namespace

// ---- the external files ----------------------------------------------------------------------

struct ExternalCase {
    const char* file;
    ParticleFormat format;
    std::size_t count;
    double minExtent, maxExtent;  // plausible bounding-box edge range (world units)
};

// Counts from tests/data/external/README.md (bunny: 7,706 although the name says 7705;
// the file's own POINTS line says 7706).
const ExternalCase kExternalCases[] = {
    {"bunny_frame_14_7705_particles.vtk", ParticleFormat::VtkLegacy, 7706, 0.2, 50},
    {"cube_2366_particles.vtk", ParticleFormat::VtkLegacy, 2366, 0.2, 50},
    {"dam_break_frame_9_6859_particles.bgeo", ParticleFormat::BgeoV5, 6859, 0.2, 50},
    {"dam_break_frame_23_24389_particles.bgeo", ParticleFormat::BgeoV5, 24389, 0.2, 50},
    {"double_dam_break_frame_26_4732_particles.vtk", ParticleFormat::VtkLegacy, 4732, 0.2, 50},
    {"hilbert_46843_particles.bgeo", ParticleFormat::BgeoV5, 46843, 0.2, 50},
    {"octocat_32614_particles.bgeo", ParticleFormat::BgeoV5, 32614, 0.2, 50},
    {"free_particles_1000_particles.vtk", ParticleFormat::VtkLegacy, 1000, 2.0, 1000},
};

TEST(FormatsExternal, ReadmeTableMatchesExpectedCounts) {
    std::ifstream in(kExternal + "/README.md");
    ASSERT_TRUE(in) << "README missing in " << kExternal;
    const std::regex row(R"(^\|\s*([^|\s]+)\s*\|[^|]*\|\s*([0-9,]+)\s*\|)");
    std::map<std::string, std::size_t> table;
    std::string line;
    while (std::getline(in, line)) {
        std::smatch m;
        if (std::regex_search(line, m, row)) {
            std::string digits = m[2];
            digits.erase(std::remove(digits.begin(), digits.end(), ','), digits.end());
            table[m[1]] = std::stoul(digits);
        }
    }
    EXPECT_EQ(table.size(), std::size(kExternalCases));
    for (const auto& c : kExternalCases) {
        ASSERT_TRUE(table.count(c.file)) << c.file << " not in the README table";
        EXPECT_EQ(table[c.file], c.count) << c.file;
    }
}

TEST(FormatsExternal, EveryFileDetectedAndReadWithTheReadmeCount) {
    std::set<std::string> seen;
    for (const auto& c : kExternalCases) {
        SCOPED_TRACE(c.file);
        const std::string path = kExternal + "/" + c.file;
        seen.insert(c.file);
        EXPECT_EQ(detectParticleFormat(path), c.format) << formatName(detectParticleFormat(path));
        const ParticleFrame f = readParticleFile(path);
        EXPECT_EQ(f.size(), c.count);
        EXPECT_FALSE(f.hasRadius());  // neither BGEO nor VTK stores one
        Eigen::AlignedBox3d box;
        for (const Vec3d& p : f.position) {
            ASSERT_TRUE(p.allFinite());
            box.extend(p);
        }
        const Vec3d ext = box.sizes();
        EXPECT_GT(ext.maxCoeff(), c.minExtent);
        EXPECT_LT(ext.maxCoeff(), c.maxExtent);
        EXPECT_LT(box.min().cwiseAbs().maxCoeff(), 1e4);
        for (const auto& [name, values] : f.extra) {
            EXPECT_EQ(values.size(), f.size()) << name;
        }
        if (!f.velocity.empty()) {
            EXPECT_EQ(f.velocity.size(), f.size());
        }
        if (!f.id.empty()) {
            EXPECT_EQ(f.id.size(), f.size());
            EXPECT_EQ(std::set<std::int64_t>(f.id.begin(), f.id.end()).size(), f.size()) << "ids not unique";
        }
    }
    // Every data file of the folder is covered (README.md and LICENSE are not data).
    for (const auto& e : fs::directory_iterator(kExternal)) {
        if (e.path().filename() != "README.md" && e.path().filename() != "LICENSE") {
            EXPECT_TRUE(seen.count(e.path().filename().string())) << e.path();
        }
    }
}

TEST(FormatsExternal, AttributesOfSplishSplashFiles) {
    // SPlisHSPlasH BGEO: id (int), density (float), velocity (vector).
    const ParticleFrame b = readBgeo(kExternal + "/dam_break_frame_9_6859_particles.bgeo");
    EXPECT_EQ(b.id.size(), b.size());
    EXPECT_EQ(b.density.size(), b.size());
    EXPECT_EQ(b.velocity.size(), b.size());
    // SPlisHSPlasH VTK: SCALARS id unsigned_int + FIELD velocity.
    const ParticleFrame v = readVtkLegacy(kExternal + "/bunny_frame_14_7705_particles.vtk");
    EXPECT_EQ(v.id.size(), v.size());
    EXPECT_EQ(v.velocity.size(), v.size());
}

// ---- round trips of files written here ---------------------------------------------------------

TEST(FormatsVtk, BinaryUnstructuredGridRoundTrip) {
    const ParticleFrame f = sampleFrame(103);
    const std::string path = scratchFile("rt_binary.vtk");
    writeBytes(path, vtkFile(f, /*binary=*/true, /*polydata=*/false));
    EXPECT_EQ(detectParticleFormat(path), ParticleFormat::VtkLegacy);
    const ParticleFrame r = readParticleFile(path);
    expectFramesMatch(f, r, 0.0);
    EXPECT_TRUE(r.position_is_double);
    ASSERT_EQ(r.mass.size(), f.size());
    EXPECT_FLOAT_EQ(r.mass[5], 0.125f);
    ASSERT_TRUE(r.extra.count("temperature"));
    EXPECT_DOUBLE_EQ(r.extra.at("temperature")[3], 303.0);
    EXPECT_FALSE(r.extra.count("nrm"));
    EXPECT_DOUBLE_EQ(r.time, 2.5);
}

TEST(FormatsVtk, AsciiPolydataRoundTrip) {
    const ParticleFrame f = sampleFrame(57);
    const std::string path = scratchFile("rt_ascii.vtk");
    writeBytes(path, vtkFile(f, /*binary=*/false, /*polydata=*/true));
    const ParticleFrame r = readParticleFile(path);
    expectFramesMatch(f, r, 1e-12);
    ASSERT_EQ(r.mass.size(), f.size());
    EXPECT_DOUBLE_EQ(r.time, 2.5);
}

TEST(FormatsVtk, FloatPointsWithoutPointData) {
    const std::string path = scratchFile("plain_points.vtk");
    writeBytes(path, "# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 2 float\n0 0 0 1 2 3\n");
    const ParticleFrame r = readVtkLegacy(path);
    ASSERT_EQ(r.size(), 2u);
    EXPECT_EQ(r.position[1], Vec3d(1, 2, 3));
    EXPECT_FALSE(r.position_is_double);
}

TEST(FormatsBgeo, PlainUncompressedRoundTrip) {
    const ParticleFrame f = sampleFrame(77);
    const std::string path = scratchFile("plain.bgeo");
    writeBytes(path, bgeoFile(f));
    EXPECT_EQ(detectParticleFormat(path), ParticleFormat::BgeoV5);
    const ParticleFrame r = readParticleFile(path);
    expectFramesMatch(f, r, 1e-6);
    ASSERT_TRUE(r.extra.count("temperature"));
    EXPECT_DOUBLE_EQ(r.extra.at("temperature")[2], 282.0);
    EXPECT_FALSE(r.extra.count("material"));  // indexed strings are skipped
}

TEST(FormatsBgeo, GzipRoundTrip) {
    const ParticleFrame f = sampleFrame(40);
    const std::string path = scratchFile("zipped.bgeo");
    const std::string raw = bgeoFile(f);
    gzFile gz = gzopen(path.c_str(), "wb");
    ASSERT_TRUE(gz);
    gzwrite(gz, raw.data(), unsigned(raw.size()));
    gzclose(gz);
    EXPECT_EQ(detectParticleFormat(path), ParticleFormat::BgeoV5);
    expectFramesMatch(f, readParticleFile(path), 1e-6);
}

TEST(FormatsH5Part, CacheWrittenByWriteH5PartIsDetected) {
    ParticleFrame f = sampleFrame(20);
    f.particle_radius = 0.025;
    const std::string path = scratchFile("cache.h5part");
    writeH5Part(path, f);
    EXPECT_EQ(detectParticleFormat(path), ParticleFormat::H5Part);
    const ParticleFrame r = readParticleFile(path);
    EXPECT_EQ(r.size(), f.size());
    EXPECT_DOUBLE_EQ(r.particle_radius, 0.025);
}

TEST(FormatsH5Part, ExternalFilesSurviveConversionToH5Part) {
    // What aniso_convert does, in-process: read, set the README's radius, write, read back.
    for (const auto& c : kExternalCases) {
        SCOPED_TRACE(c.file);
        ParticleFrame f = readParticleFile(kExternal + "/" + c.file);
        f.particle_radius = 0.025;
        const std::string out = scratchFile(std::string(c.file) + ".h5part");
        writeH5Part(out, f);
        const ParticleFrame r = readParticleFile(out);
        ASSERT_EQ(r.size(), c.count);
        EXPECT_DOUBLE_EQ(r.particle_radius, 0.025);
        expectFramesMatch(f, r, 0.0);
    }
}

// ---- PySPH ----------------------------------------------------------------------------------

namespace {

void writeStrAttr(H5::H5Object& obj, const char* name, const std::string& value) {
    const H5::StrType t(H5::PredType::C_S1, H5T_VARIABLE);
    obj.createAttribute(name, t, H5::DataSpace(H5S_SCALAR)).write(t, value);
}
template <class T>
void writeScalarAttr(H5::H5Object& obj, const char* name, const H5::PredType& type, T value) {
    obj.createAttribute(name, type, H5::DataSpace(H5S_SCALAR)).write(type, &value);
}
void writeBoolAttr(H5::H5Object& obj, const char* name, bool value) {
    // numpy bool as h5py writes it: 8-bit enum FALSE=0, TRUE=1
    H5::EnumType t(H5::IntType(H5::PredType::NATIVE_INT8));
    std::int8_t f = 0, tr = 1;
    t.insert("FALSE", &f);
    t.insert("TRUE", &tr);
    std::int8_t v = value ? 1 : 0;
    obj.createAttribute(name, t, H5::DataSpace(H5S_SCALAR)).write(t, &v);
}
void writeProp(H5::Group& arrays, const std::string& name, const std::vector<double>& values, bool stored = true) {
    const hsize_t n = stored ? values.size() : 0;
    H5::DSetCreatPropList plist;  // PySPH writes stored arrays gzip-compressed (level 9)
    if (n > 0) {
        plist.setChunk(1, &n);
        plist.setDeflate(9);
    }
    H5::DataSet ds = arrays.createDataSet(name, stored ? H5::PredType::IEEE_F64LE : H5::PredType::IEEE_F32LE,
                                          H5::DataSpace(1, &n), plist);
    if (stored && n) ds.write(values.data(), H5::PredType::NATIVE_DOUBLE);
    writeStrAttr(ds, "name", name);
    writeStrAttr(ds, "type", "double");
    writeScalarAttr(ds, "default", H5::PredType::NATIVE_DOUBLE, 0.0);
    writeScalarAttr(ds, "stride", H5::PredType::NATIVE_INT64, std::int64_t(1));
    writeBoolAttr(ds, "stored", stored);
}

// A dam-break block: nx*ny*nz particles at spacing dx, water (rho = 1000 kg/m^3).
struct PySphBlock {
    int nx = 10, ny = 8, nz = 6;
    double dx = 0.02;          // m
    double rho = 1000.0;       // kg/m^3
    bool withMass = true;
};

void addArray(H5::Group& particles, const std::string& name, const PySphBlock& b) {
    H5::Group grp = particles.createGroup(name);
    grp.createGroup("constants");
    H5::Group arrays = grp.createGroup("arrays");
    std::vector<double> x, y, z, u, v, w, rho, m, h, gid;
    int k = 0;
    for (int i = 0; i < b.nx; ++i)
        for (int j = 0; j < b.ny; ++j)
            for (int l = 0; l < b.nz; ++l, ++k) {
                x.push_back((i + 0.5) * b.dx);
                y.push_back((j + 0.5) * b.dx);
                z.push_back((l + 0.5) * b.dx);
                u.push_back(0.1 * i);
                v.push_back(-9.81 * 0.01);
                w.push_back(0.0);
                // density varies by +-2% around rest, mass is uniform
                rho.push_back(b.rho * (1.0 + 0.02 * std::sin(double(k))));
                m.push_back(b.rho * b.dx * b.dx * b.dx);
                h.push_back(1.3 * b.dx);
                gid.push_back(k);
            }
    writeProp(arrays, "x", x);
    writeProp(arrays, "y", y);
    writeProp(arrays, "z", z);
    writeProp(arrays, "u", u);
    writeProp(arrays, "v", v);
    writeProp(arrays, "w", w);
    writeProp(arrays, "rho", rho);
    if (b.withMass) writeProp(arrays, "m", m);
    writeProp(arrays, "h", h);
    writeProp(arrays, "gid", gid);
    writeProp(arrays, "au", {}, /*stored=*/false);  // placeholder, as PySPH writes unsaved props
}

std::string writePySph(const std::string& name, const std::vector<std::pair<std::string, PySphBlock>>& arrays) {
    const std::string path = scratchFile(name);
    H5::H5File file(path, H5F_ACC_TRUNC);
    H5::Group solver = file.createGroup("solver_data");
    writeScalarAttr(solver, "t", H5::PredType::NATIVE_DOUBLE, 0.75);
    writeScalarAttr(solver, "dt", H5::PredType::NATIVE_DOUBLE, 1e-4);
    writeScalarAttr(solver, "count", H5::PredType::NATIVE_INT64, std::int64_t(7500));
    H5::Group particles = file.createGroup("particles");
    for (const auto& [n, b] : arrays) addArray(particles, n, b);
    return path;
}

}  // namespace

TEST(FormatsPySph, DamBreakBlockReadsWithVolumeRadius) {
    PySphBlock fluid, wall;
    wall.nx = 3;
    wall.dx = 0.04;
    const std::string path = writePySph("dam_break_07500.hdf5", {{"boundary", wall}, {"fluid", fluid}});
    EXPECT_EQ(detectParticleFormat(path), ParticleFormat::PySph);
    const ParticleFrame f = readParticleFile(path);  // default: "fluid"
    ASSERT_EQ(f.size(), std::size_t(10 * 8 * 6));
    EXPECT_TRUE(f.position_is_double);
    EXPECT_NEAR(f.position[0].x(), 0.01, 1e-15);
    ASSERT_EQ(f.velocity.size(), f.size());
    EXPECT_FLOAT_EQ(f.velocity[60].x(), 0.1f);
    ASSERT_EQ(f.density.size(), f.size());
    ASSERT_EQ(f.mass.size(), f.size());
    ASSERT_EQ(f.id.size(), f.size());
    EXPECT_EQ(f.id[17], 17);
    EXPECT_DOUBLE_EQ(f.time, 0.75);
    EXPECT_FALSE(f.extra.count("au"));  // stored = false
    EXPECT_TRUE(f.extra.count("h"));
    // r = 0.5 * cbrt(median(m/rho)) ~ dx/2 (density within 2% of rest: within 0.7% in r)
    EXPECT_NEAR(f.particle_radius, 0.5 * fluid.dx, 0.5 * fluid.dx * 0.007);

    ReadOptions opt;
    opt.pysphArray = "boundary";
    const ParticleFrame w = readParticleFile(path, opt);
    EXPECT_EQ(w.size(), std::size_t(3 * 8 * 6));
    EXPECT_NEAR(w.particle_radius, 0.02, 0.02 * 0.007);

    opt.pysphArray = "solid";
    expectInputError([&] { readParticleFile(path, opt); }, path, "boundary, fluid");
    EXPECT_EQ(pysphArrayNames(path), (std::vector<std::string>{"boundary", "fluid"}));
}

TEST(FormatsPySph, RadiusFallsBackToHalfSmoothingLength) {
    PySphBlock b;
    b.withMass = false;
    const std::string path = writePySph("no_mass_00000.hdf5", {{"water", b}});
    const ParticleFrame f = readParticleFile(path);  // the only array, not named fluid
    EXPECT_EQ(f.size(), std::size_t(480));
    EXPECT_TRUE(f.mass.empty());
    EXPECT_NEAR(f.particle_radius, 0.5 * 1.3 * b.dx, 1e-12);
}

TEST(FormatsPySph, SeveralArraysWithoutFluidIsAnErrorListingNames) {
    const std::string path = writePySph("two_00000.hdf5", {{"water", {}}, {"oil", {}}});
    expectInputError([&] { readParticleFile(path); }, path, "oil, water");
}

TEST(FormatsPySph, RadiusRule) {
    // 3-D: V = 8e-6 m^3 -> d = 0.02 m -> r = 0.01 m; the median ignores outliers and bad values.
    EXPECT_NEAR(pysphRadiusEstimate({8e-3, 8e-3, 8e-3, 1.0, -1}, {1000, 1000, 1000, 1e-9, 1000}, {}, false),
                0.01, 1e-12);
    // 2-D: m/rho is an area: A = 4e-4 m^2 -> d = 0.02 -> r = 0.01.
    EXPECT_NEAR(pysphRadiusEstimate({0.4}, {1000}, {}, true), 0.01, 1e-12);
    EXPECT_NEAR(pysphRadiusEstimate({}, {}, {0.026, 0.026}, false), 0.013, 1e-12);
    EXPECT_TRUE(std::isnan(pysphRadiusEstimate({}, {}, {}, false)));
}

// ---- malformed input: InputError naming the file, never a crash --------------------------------

// Issue 17 item 12: a symbolic link loop was reported as "no such file".
TEST(FormatsErrors, SymlinkLoopIsNamed) {
    const std::string a = scratchFile("loop_a.h5part"), b = scratchFile("loop_b.h5part");
    fs::remove(a);
    fs::remove(b);
    fs::create_symlink(b, a);
    fs::create_symlink(a, b);
    expectInputError([&] { readParticleFile(a); }, a, "symbolic link loop");
    expectInputError([&] { readH5PartStep(a); }, a, "symbolic link loop");
    const std::string dangling = scratchFile("dangling.h5part");
    fs::remove(dangling);
    fs::create_symlink(scratchFile("nothing_here.h5part"), dangling);
    expectInputError([&] { readParticleFile(dangling); }, dangling, "no such file");
}

TEST(FormatsErrors, MissingEmptyDirectoryGarbage) {
    const std::string missing = scratchFile("does_not_exist.bgeo");
    expectInputError([&] { readParticleFile(missing); }, missing, "no such file");
    expectInputError([&] { detectParticleFormat(missing); }, missing);

    const std::string dir = scratchFile("a_directory.vtk");
    fs::create_directories(dir);
    expectInputError([&] { readParticleFile(dir); }, dir, "directory");

    const std::string empty = scratchFile("empty.bgeo");
    writeBytes(empty, "");
    expectInputError([&] { readParticleFile(empty); }, empty, "empty");

    const std::string garbage = scratchFile("garbage.bin");
    std::mt19937 rng(42);
    std::string g(4096, '\0');
    for (char& c : g) c = static_cast<char>(rng());
    g[0] = 'X';
    writeBytes(garbage, g);
    EXPECT_EQ(detectParticleFormat(garbage), ParticleFormat::Unknown);
    expectInputError([&] { readParticleFile(garbage); }, garbage, "unknown format");

    const std::string otherHdf5 = scratchFile("other.h5");
    { H5::H5File f(otherHdf5, H5F_ACC_TRUNC); f.createGroup("mesh"); }
    expectInputError([&] { readParticleFile(otherHdf5); }, otherHdf5, "neither");
}

TEST(FormatsErrors, VdbFileWithoutARegisteredReader) {
    // OpenVDB's magic number (0x56444220, little-endian int64) then anything: detected as OpenVDB
    // points by content; this program (aniso_formats alone, no OpenVDB) registered no reader.
    const std::string vdb = scratchFile("points.vdb");
    writeBytes(vdb, std::string("\x20\x42\x44\x56\0\0\0\0", 8) + std::string(64, '\x01'));
    EXPECT_EQ(detectParticleFormat(vdb), ParticleFormat::VdbPoints);
    EXPECT_STREQ(formatName(ParticleFormat::VdbPoints), "OpenVDB points");
    expectInputError([&] { readParticleFile(vdb); }, vdb, "no OpenVDB points reader");
    // The formats read here cannot be replaced by a registered reader.
    EXPECT_THROW(registerParticleReader(ParticleFormat::H5Part, nullptr), UsageError);
}

TEST(FormatsErrors, TruncatedGzipBgeo) {
    const std::string src = readBytes(kExternal + "/dam_break_frame_9_6859_particles.bgeo");
    const std::string path = scratchFile("truncated.bgeo");
    writeBytes(path, src.substr(0, src.size() / 2));
    EXPECT_EQ(detectParticleFormat(path), ParticleFormat::BgeoV5);
    expectInputError([&] { readParticleFile(path); }, path);
}

// Issue 17 item 12: a gzip BGEO without its CRC trailer (or with a wrong one) was accepted:
// the reader stopped after the points and zlib never saw the trailer.
TEST(FormatsErrors, GzipBgeoWithoutOrWithWrongCrcTrailer) {
    const ParticleFrame f = sampleFrame(20000);  // large: format detection stops before the trailer
    const std::string good = scratchFile("crc_good.bgeo");
    writeGzip(good, bgeoFile(f));
    expectFramesMatch(f, readParticleFile(good), 1e-6);
    const std::string bytes = readBytes(good);
    const std::string noTrailer = scratchFile("crc_missing.bgeo");
    writeBytes(noTrailer, bytes.substr(0, bytes.size() - 8));  // CRC-32 and ISIZE gone
    expectInputError([&] { readParticleFile(noTrailer); }, noTrailer, "gzip stream truncated or failing its CRC check");
    std::string flipped = bytes;
    flipped[flipped.size() - 6] = char(flipped[flipped.size() - 6] ^ 0x01);  // inside the CRC
    const std::string wrong = scratchFile("crc_wrong.bgeo");
    writeBytes(wrong, flipped);
    expectInputError([&] { readParticleFile(wrong); }, wrong);  // zlib's "incorrect data check" or ours
}

TEST(FormatsErrors, BgeoAnnouncingHugeCountsDoesNotAllocateFirst) {
    const ParticleFrame f = sampleFrame(3);
    const std::string plain = scratchFile("huge_plain.bgeo");
    writeBytes(plain, bgeoFile(f, 0x7fffffff));
    expectInputError([&] { readParticleFile(plain); }, plain, "truncated");
    // gzip: the size is unknown up front; arrays only grow with the data actually there.
    const std::string zipped = scratchFile("huge_zipped.bgeo");
    const std::string raw = bgeoFile(f, 0x7fffffff);
    gzFile gz = gzopen(zipped.c_str(), "wb");
    gzwrite(gz, raw.data(), unsigned(raw.size()));
    gzclose(gz);
    expectInputError([&] { readParticleFile(zipped); }, zipped, "truncated");
    // negative count
    const std::string neg = scratchFile("negative.bgeo");
    std::string r2 = bgeoFile(f);
    r2[9] = char(0xff);
    writeBytes(neg, r2);
    expectInputError([&] { readParticleFile(neg); }, neg);
}

TEST(FormatsErrors, VtkWithFewerPointsThanAnnounced) {
    ParticleFrame f = sampleFrame(50);
    for (bool binary : {true, false}) {
        std::string s = vtkFile(f, binary, false);
        const std::string announced = "POINTS 50 double";
        s.replace(s.find(announced), announced.size(), "POINTS 5000 double");
        const std::string path = scratchFile(binary ? "short_binary.vtk" : "short_ascii.vtk");
        // cut right after the point block so only 50 points' worth of data can follow
        writeBytes(path, s.substr(0, s.find("POINTS") + 30 + 50 * 24));
        expectInputError([&] { readParticleFile(path); }, path, "truncated");
    }
    const std::string huge = scratchFile("huge.vtk");
    writeBytes(huge, "# vtk DataFile Version 4.1\nx\nBINARY\nDATASET POLYDATA\nPOINTS 2147483648 float\n\x3f\x80");
    expectInputError([&] { readParticleFile(huge); }, huge, "truncated");
    const std::string bad = scratchFile("badtype.vtk");
    writeBytes(bad, "# vtk DataFile Version 4.1\nx\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\n");
    expectInputError([&] { readParticleFile(bad); }, bad, "not supported");
}

// Cut and corrupt every external file at many places: each read must succeed or throw
// InputError (a crash or another exception fails the test).
TEST(FormatsErrors, TruncatedAndCorruptedExternalFilesNeverCrash) {
    std::mt19937 rng(7);
    int errors = 0, reads = 0;
    for (const auto& c : kExternalCases) {
        const std::string path = kExternal + "/" + c.file;
        const bool gz = c.format == ParticleFormat::BgeoV5;
        const std::string src = gz ? gunzip(path) : readBytes(path);  // corrupt the payload
        for (int trial = 0; trial < 40; ++trial) {
            std::string bytes = src;
            if (gz && trial % 4 == 2) {  // cut the compressed stream itself
                const std::string zipped = readBytes(path);
                bytes = zipped.substr(0, std::uniform_int_distribution<std::size_t>(0, zipped.size() - 1)(rng));
            } else if (trial % 2 == 0) {
                bytes.resize(std::uniform_int_distribution<std::size_t>(0, bytes.size() - 1)(rng));
            } else {
                // flip bytes in the first 600 (headers, section lines, counts)
                for (int k = 0; k < 4; ++k)
                    bytes[std::uniform_int_distribution<std::size_t>(0, std::min<std::size_t>(600, bytes.size() - 1))(rng)] ^=
                        static_cast<char>(1 + rng() % 255);
            }
            const std::string out = scratchFile("fuzz_" + std::to_string(trial) + (gz ? ".bgeo" : ".vtk"));
            writeBytes(out, bytes);
            try {
                const ParticleFrame f = readParticleFile(out);
                ++reads;
                for (const auto& [n, v] : f.extra) ASSERT_EQ(v.size(), f.size());
            } catch (const InputError& e) {
                ++errors;
                EXPECT_NE(std::string(e.what()).find(out), std::string::npos) << e.what();
            }
        }
    }
    EXPECT_GT(errors, 0);
    std::printf("fuzz: %d reads succeeded, %d InputErrors\n", reads, errors);
}
