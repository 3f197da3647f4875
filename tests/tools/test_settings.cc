// SurfaceSettings.cc: method names, lengths, ranges, and the one conversion to world units.
#include "surface/SurfaceSettings.h"

#include "core/Errors.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

namespace aniso {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The UsageError message of `fn`, or "" when it does not throw one.
std::string usageMessage(const std::function<void()>& fn) {
    try {
        fn();
    } catch (const UsageError& e) {
        return e.what();
    }
    return "";
}

TEST(SettingsMethod, NamesRoundTrip) {
    for (SurfaceMethod m : {SurfaceMethod::Isotropic, SurfaceMethod::ZhuBridson, SurfaceMethod::YuTurk,
                            SurfaceMethod::Wang})
        EXPECT_EQ(parseMethod(methodName(m)), m);
    EXPECT_STREQ(methodName(SurfaceMethod::Isotropic), "isotropic");
    EXPECT_STREQ(methodName(SurfaceMethod::ZhuBridson), "zhu-bridson");
    EXPECT_STREQ(methodName(SurfaceMethod::YuTurk), "yu-turk");
    EXPECT_STREQ(methodName(SurfaceMethod::Wang), "wang");
}

TEST(SettingsMethod, UnknownNameListsTheChoices) {
    const std::string message = usageMessage([] { parseMethod("marching"); });
    EXPECT_NE(message.find("marching"), std::string::npos) << message;
    EXPECT_NE(message.find("yu-turk"), std::string::npos) << message;
    EXPECT_FALSE(usageMessage([] { parseMethod(""); }).empty());
    EXPECT_FALSE(usageMessage([] { parseMethod("Wang "); }).empty());
}

TEST(SettingsLength, ParsesRadiiAndWorldUnits) {
    const Length a = Length::parse("0.5r");
    EXPECT_TRUE(a.inRadii);
    EXPECT_EQ(a.value, 0.5);
    const Length b = Length::parse("4R");
    EXPECT_TRUE(b.inRadii);
    EXPECT_EQ(b.value, 4.0);
    const Length c = Length::parse("0.0125");
    EXPECT_FALSE(c.inRadii);
    EXPECT_EQ(c.value, 0.0125);
    EXPECT_EQ(Length::parse("1e-3").value, 1e-3);
    EXPECT_EQ(Length::parse("2.5e-1r").value, 0.25);
    EXPECT_EQ(Length::parse("0").value, 0.0);  // parses; validateSettings rejects it
}

TEST(SettingsLength, RejectsNegativeNanAndGarbageNamingTheText) {
    for (const char* text : {"-0.5r", "-1", "-0", "nan", "NaNr", "inf", "-infr", "abc", "", "r", "R", "0.5x",
                             "0.5rr", " 0.5", "0.5 ", "0.5 r", "1,5", "0x10", "1e999", "0.5m"}) {
        const std::string message = usageMessage([&] { Length::parse(text); });
        ASSERT_FALSE(message.empty()) << "accepted '" << text << "'";
        EXPECT_NE(message.find("'" + std::string(text) + "'"), std::string::npos) << message;
    }
}

TEST(SettingsLength, StrRoundTrips) {
    EXPECT_EQ(Length::parse("0.5r").str(), "0.5r");
    EXPECT_EQ(Length::parse("0.0125").str(), "0.0125");
    for (const char* text : {"0.1", "0.3r", "1e-07", "123456.789r"}) {
        const Length l = Length::parse(text);
        const Length back = Length::parse(l.str());
        EXPECT_EQ(back.value, l.value) << text;
        EXPECT_EQ(back.inRadii, l.inRadii) << text;
    }
}

TEST(SettingsValidate, DefaultsAreValid) { EXPECT_NO_THROW(validateSettings(SurfaceSettings{})); }

TEST(SettingsValidate, MessageNamesParameterValueAndRange) {
    SurfaceSettings s;
    s.eta = 0.9;
    EXPECT_EQ(usageMessage([&] { validateSettings(s); }), "eta 0.9: must be >= 1");
    s = {};
    s.isoValue = 1;
    EXPECT_EQ(usageMessage([&] { validateSettings(s); }), "isoValue 1: must be in (0, 1)");
    s = {};
    s.lambda = 1.5;
    EXPECT_EQ(usageMessage([&] { validateSettings(s); }), "lambda 1.5: must be in [0, 1]");
    s = {};
    s.voxelSize = Length{0, true};
    const std::string voxel = usageMessage([&] { validateSettings(s); });
    EXPECT_EQ(voxel.rfind("voxelSize 0r: must be > 0", 0), 0u) << voxel;
}

TEST(SettingsValidate, EveryRangeIsChecked) {
    struct Case {
        const char* option;
        std::function<void(SurfaceSettings&)> set;
    };
    const Case cases[] = {
        {"particleRadius", [](SurfaceSettings& s) { s.particleRadius = -0.01; }},
        {"particleRadius", [](SurfaceSettings& s) { s.particleRadius = 0; }},
        {"particleRadius", [](SurfaceSettings& s) { s.particleRadius = std::numeric_limits<double>::infinity(); }},
        {"voxelSize", [](SurfaceSettings& s) { s.voxelSize = Length{0, false}; }},
        {"kernelRadius", [](SurfaceSettings& s) { s.kernelRadius = Length{0, true}; }},
        {"neighbourRadius", [](SurfaceSettings& s) { s.neighbourRadius = Length{-1, true}; }},
        {"isoValue", [](SurfaceSettings& s) { s.isoValue = 0; }},
        {"isoValue", [](SurfaceSettings& s) { s.isoValue = -0.5; }},
        {"kr", [](SurfaceSettings& s) { s.kr = 0.99; }},
        {"kn", [](SurfaceSettings& s) { s.kn = 0; }},
        {"nEps", [](SurfaceSettings& s) { s.nEps = -1; }},
        {"lambda", [](SurfaceSettings& s) { s.lambda = -0.1; }},
        {"lambda", [](SurfaceSettings& s) { s.lambda = kNaN; }},
        {"eta", [](SurfaceSettings& s) { s.eta = kNaN; }},
        {"ks", [](SurfaceSettings& s) { s.ks = -1400; }},
        {"adaptivity", [](SurfaceSettings& s) { s.adaptivity = 1.01; }},
        {"halfWidthVoxels", [](SurfaceSettings& s) { s.halfWidthVoxels = 0.5; }},
        {"maxVoxels", [](SurfaceSettings& s) { s.maxVoxels = 0; }},
        {"meshSmoothingIterations", [](SurfaceSettings& s) { s.meshSmoothingIterations = -1; }},
        {"meshSmoothingIterations", [](SurfaceSettings& s) { s.meshSmoothingIterations = 1001; }},
        {"meshSmoothingFeatureAngle", [](SurfaceSettings& s) { s.meshSmoothingFeatureAngle = -1; }},
        {"meshSmoothingFeatureAngle", [](SurfaceSettings& s) { s.meshSmoothingFeatureAngle = kNaN; }},
        {"meshSmoothingFeatureAngle", [](SurfaceSettings& s) { s.meshSmoothingFeatureAngle = 180.5; }},
    };
    for (const Case& c : cases) {
        SurfaceSettings s;
        c.set(s);
        const std::string message = usageMessage([&] { validateSettings(s); });
        EXPECT_EQ(message.rfind(std::string(c.option) + " ", 0), 0u) << c.option << ": '" << message << "'";
        EXPECT_NE(message.find("must be"), std::string::npos) << message;
        // The library names the settings field, never a program's flag (issue 15).
        EXPECT_EQ(message.find("--"), std::string::npos) << message;
        try {
            validateSettings(s);
        } catch (const SettingError& e) {
            EXPECT_EQ(e.setting, c.option);
            EXPECT_EQ(e.named("--x"), "--x" + message.substr(e.setting.size()));
        }
    }
}

TEST(SettingsValidate, BoundariesAreInside) {
    SurfaceSettings s;
    s.kr = 1;
    s.eta = 1;
    s.nEps = 0;
    s.lambda = 0;
    s.adaptivity = 1;
    s.halfWidthVoxels = 1;
    s.meshSmoothingIterations = 0;
    s.meshSmoothingFeatureAngle = 0;
    EXPECT_NO_THROW(validateSettings(s));
    s.lambda = 1;
    s.adaptivity = 0;
    s.meshSmoothingIterations = 1000;
    s.meshSmoothingFeatureAngle = 180;
    EXPECT_NO_THROW(validateSettings(s));
}

TEST(SettingsResolve, RadiusMultiplesBecomeWorldUnits) {
    SurfaceSettings s;  // 0.5r, 4r, 8r
    const ResolvedSettings r = resolveSettings(s, 0.02);
    EXPECT_DOUBLE_EQ(r.particleRadius, 0.02);
    EXPECT_DOUBLE_EQ(r.voxelSize, 0.01);
    EXPECT_DOUBLE_EQ(r.kernelRadius, 0.08);
    EXPECT_DOUBLE_EQ(r.neighbourRadius, 0.16);
    EXPECT_DOUBLE_EQ(r.particleVolume, 0.04 * 0.04 * 0.04);
}

TEST(SettingsResolve, IsoValueDefaultsPerMethod) {
    SurfaceSettings s;  // isoValue NaN: the method's default
    for (SurfaceMethod m : {SurfaceMethod::Isotropic, SurfaceMethod::ZhuBridson, SurfaceMethod::YuTurk,
                            SurfaceMethod::Wang}) {
        s.method = m;
        EXPECT_EQ(resolveSettings(s, 0.02).isoValue, defaultIsoValue(m)) << methodName(m);
    }
    EXPECT_EQ(defaultIsoValue(SurfaceMethod::Isotropic), 0.5);
    EXPECT_EQ(defaultIsoValue(SurfaceMethod::Wang), 0.3);
    s.isoValue = 0.42;
    EXPECT_EQ(resolveSettings(s, 0.02).isoValue, 0.42);
}

TEST(SettingsResolve, AbsoluteValuesUntouched) {
    SurfaceSettings s;
    s.voxelSize = Length::parse("0.0125");
    s.kernelRadius = Length::parse("0.3");
    const ResolvedSettings r = resolveSettings(s, 0.02);
    EXPECT_EQ(r.voxelSize, 0.0125);
    EXPECT_EQ(r.kernelRadius, 0.3);
    EXPECT_DOUBLE_EQ(r.neighbourRadius, 0.16);
}

TEST(SettingsResolve, CommandLineRadiusWinsOverTheCache) {
    SurfaceSettings s;
    s.particleRadius = 0.1;
    const ResolvedSettings r = resolveSettings(s, 0.02);
    EXPECT_DOUBLE_EQ(r.particleRadius, 0.1);
    EXPECT_DOUBLE_EQ(r.voxelSize, 0.05);
    EXPECT_DOUBLE_EQ(r.particleVolume, 0.008);
    EXPECT_DOUBLE_EQ(resolveSettings(s, kNaN).particleRadius, 0.1);
}

TEST(SettingsResolve, MissingRadiusIsAUsageError) {
    const SurfaceSettings s;
    for (double cache : {kNaN, 0.0, -0.02, std::numeric_limits<double>::infinity()}) {
        const std::string message = usageMessage([&] { resolveSettings(s, cache); });
        EXPECT_NE(message.find("particleRadius"), std::string::npos) << cache << ": " << message;
    }
}

// Issue 17 item 12: a stored NaN particle_radius was reported as "no particle_radius attribute".
TEST(SettingsResolve, StoredNaNRadiusIsNamedAsStored) {
    const SurfaceSettings s;
    const std::string stored = usageMessage([&] { resolveSettings(s, kNaN, true); });
    EXPECT_NE(stored.find("the cache's particle_radius is nan"), std::string::npos) << stored;
    EXPECT_NE(stored.find("particleRadius"), std::string::npos) << stored;
    const std::string absent = usageMessage([&] { resolveSettings(s, kNaN, false); });
    EXPECT_NE(absent.find("no particle_radius attribute"), std::string::npos) << absent;
}

TEST(SettingsResolve, ValidatesFirstAndCopiesScalars) {
    SurfaceSettings s;
    s.method = SurfaceMethod::YuTurk;
    s.isoValue = 0.6;
    s.kr = 3;
    s.kn = 0.4;
    s.nEps = 10;
    s.lambda = 0.5;
    s.eta = 1.3;
    s.scale = KernelScale::YuTurkKs;
    s.ks = 1000;
    s.eigenSolver = EigenSolver::Direct;
    s.adaptivity = 0.2;
    s.halfWidthVoxels = 4;
    s.maxVoxels = 1e6;
    s.meshSmoothingIterations = 7;
    s.meshSmoothingFeatureAngle = 12;
    const ResolvedSettings r = resolveSettings(s, 1.0);
    EXPECT_EQ(r.method, SurfaceMethod::YuTurk);
    EXPECT_EQ(r.isoValue, 0.6);
    EXPECT_EQ(r.kr, 3);
    EXPECT_EQ(r.kn, 0.4);
    EXPECT_EQ(r.nEps, 10);
    EXPECT_EQ(r.lambda, 0.5);
    EXPECT_EQ(r.eta, 1.3);
    EXPECT_EQ(r.scale, KernelScale::YuTurkKs);
    EXPECT_EQ(r.ks, 1000);
    EXPECT_EQ(r.eigenSolver, EigenSolver::Direct);
    EXPECT_EQ(r.adaptivity, 0.2);
    EXPECT_EQ(r.halfWidthVoxels, 4);
    EXPECT_EQ(r.maxVoxels, 1e6);
    EXPECT_EQ(r.meshSmoothing.iterations, 7);
    EXPECT_EQ(r.meshSmoothing.featureAngle, 12);
    EXPECT_EQ(r.meshSmoothing.passBand, MeshSmoothingSettings{}.passBand);  // not a user setting
    s.eta = 0.5;
    EXPECT_FALSE(usageMessage([&] { resolveSettings(s, 1.0); }).empty());
}

// The mesh smoothing holds as given at voxel 0.5 r and is scaled to smooth the same wavelengths
// in particle radii at other voxel sizes; 0 stays off.
TEST(SettingsResolve, MeshSmoothingScalesWithTheVoxel) {
    SurfaceSettings s;
    const MeshSmoothingSettings d;
    ResolvedSettings r = resolveSettings(s, 0.02);  // voxel 0.5 r
    EXPECT_EQ(r.meshSmoothing.iterations, s.meshSmoothingIterations);
    EXPECT_EQ(r.meshSmoothing.featurePreSmoothing, d.featurePreSmoothing);
    EXPECT_DOUBLE_EQ(r.meshSmoothing.passBand, d.passBand);
    EXPECT_EQ(r.meshSmoothing.featureAngle, s.meshSmoothingFeatureAngle);
    s.voxelSize = Length{1.0, true};  // twice as coarse: half the iterations, 4 x the pass band
    s.meshSmoothingIterations = 14;
    r = resolveSettings(s, 0.02);
    EXPECT_EQ(r.meshSmoothing.iterations, 7);
    EXPECT_EQ(r.meshSmoothing.featurePreSmoothing, (d.featurePreSmoothing + 1) / 2);
    EXPECT_NEAR(r.meshSmoothing.passBand, 4 * d.passBand, 1e-12);
    s.voxelSize = Length{0.005, false};  // 0.25 r in world units
    r = resolveSettings(s, 0.02);
    EXPECT_EQ(r.meshSmoothing.iterations, 28);
    EXPECT_NEAR(r.meshSmoothing.passBand, d.passBand / 4, 1e-12);
    s.voxelSize = Length{100.0, true};  // far too coarse: clamped to valid values
    r = resolveSettings(s, 0.02);
    EXPECT_EQ(r.meshSmoothing.iterations, 1);
    EXPECT_EQ(r.meshSmoothing.passBand, 0.5);
    s.meshSmoothingIterations = 0;
    EXPECT_EQ(resolveSettings(s, 0.02).meshSmoothing.iterations, 0);
}

TEST(SettingsResolve, UnderflowToZeroIsRejected) {
    SurfaceSettings s;
    s.voxelSize = Length{1e-300, true};
    EXPECT_FALSE(usageMessage([&] { resolveSettings(s, 1e-300); }).empty());
}

}  // namespace
}  // namespace aniso
