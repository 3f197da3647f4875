// Frame tokens in file names and frame lists.
#include "TestDir.h"
#include "cache/FramePattern.h"
#include "core/Errors.h"

#include <gtest/gtest.h>

#include <cstdio>

using namespace aniso;
using Frames = std::vector<std::int64_t>;

TEST(FramePattern, DetectsTokens) {
    for (const char* p : {"a.$F.h5part", "a.$F4.h5part", "a_$F9", "a.#.bgeo", "a.####.bgeo", "a.%d.vtk",
                          "a.%04d.vtk", "$F"})
        EXPECT_TRUE(hasFramePattern(p)) << p;
    for (const char* p : {"a.h5part", "", "a.$FPS.h5part", "$FSTART", "$F45", "a%s", "a%4d", "100%", "a$"})
        EXPECT_FALSE(hasFramePattern(p)) << p;
}

TEST(FramePattern, ExpandsWithZeroPadding) {
    EXPECT_EQ(expandFramePattern("fluid.$F.h5part", 12), "fluid.12.h5part");
    EXPECT_EQ(expandFramePattern("fluid.$F4.h5part", 12), "fluid.0012.h5part");
    EXPECT_EQ(expandFramePattern("fluid.####.h5part", 12), "fluid.0012.h5part");
    EXPECT_EQ(expandFramePattern("fluid.#.h5part", 12), "fluid.12.h5part");
    EXPECT_EQ(expandFramePattern("fluid.%04d.h5part", 12), "fluid.0012.h5part");
    EXPECT_EQ(expandFramePattern("fluid.%d.h5part", 12), "fluid.12.h5part");
    EXPECT_EQ(expandFramePattern("fluid.####.h5part", 123456), "fluid.123456.h5part");  // wider than the token
    EXPECT_EQ(expandFramePattern("/cache/$F3/part.$F4.bgeo", 7), "/cache/007/part.0007.bgeo");  // every token
    EXPECT_EQ(expandFramePattern("$F4", 0), "0000");
}

TEST(FramePattern, NegativeFramesArePaddedAsPrintfPadsThem) {
    // printf's %0Nd counts the '-' in the width: the reference is snprintf itself.
    for (const std::int64_t frame : {-12, -3, -1, -1234, -12345, 0, 7}) {
        for (const int width : {1, 2, 3, 4, 5, 6, 9}) {
            char ref[32];
            std::snprintf(ref, sizeof ref, "%0*lld", width, static_cast<long long>(frame));
            const std::string w = std::to_string(width);
            EXPECT_EQ(expandFramePattern("p.%0" + w + "d", frame), std::string("p.") + ref) << frame << " " << width;
            EXPECT_EQ(expandFramePattern("p." + std::string(width, '#'), frame), std::string("p.") + ref);
            EXPECT_EQ(expandFramePattern("p.$F" + w, frame), std::string("p.") + ref);
        }
    }
    EXPECT_EQ(expandFramePattern("p.$F4.h5part", -12), "p.-012.h5part");
    EXPECT_EQ(expandFramePattern("p.$F", -1), "p.-1");
    EXPECT_EQ(expandFramePattern("$F", std::numeric_limits<std::int64_t>::min()), "-9223372036854775808");
    EXPECT_EQ(expandFramePattern("$F9", std::numeric_limits<std::int64_t>::min()), "-9223372036854775808");
}

TEST(FramePattern, NoTokenIsUnchanged) {
    for (const char* p : {"fluid.h5part", "$FPS/x.h5part", "100%.h5part", ""})
        EXPECT_EQ(expandFramePattern(p, 5), p);
}

TEST(FrameRange, GoodSyntax) {
    EXPECT_EQ(parseFrameRange("12"), Frames{12});
    EXPECT_EQ(parseFrameRange("1-5"), (Frames{1, 2, 3, 4, 5}));
    EXPECT_EQ(parseFrameRange("1-10x3"), (Frames{1, 4, 7, 10}));
    EXPECT_EQ(parseFrameRange("1-240x2").size(), 120u);
    EXPECT_EQ(parseFrameRange("1-3,20,30-32"), (Frames{1, 2, 3, 20, 30, 31, 32}));
    EXPECT_EQ(parseFrameRange("5,1-3,2-6"), (Frames{5, 1, 2, 3, 4, 6}));  // order given, no duplicates
    EXPECT_EQ(parseFrameRange(" 7 , 8 "), (Frames{7, 8}));
    EXPECT_EQ(parseFrameRange("-3--1"), (Frames{-3, -2, -1}));
    EXPECT_EQ(parseFrameRange("-1-1"), (Frames{-1, 0, 1}));
    EXPECT_EQ(parseFrameRange("4-4"), Frames{4});
}

TEST(FrameRange, BadSyntaxIsAUsageErrorNamingTheText) {
    for (const char* t : {"", " ", "a", "1-", "-", "1-10x0", "1-10x-2", "10-1", "1,,2", "1,", ",1", "1-5x",
                          "1x2", "1-2-3", "1.5", "1-1000000000000", "99999999999999999999", "1 2"}) {
        try {
            parseFrameRange(t);
            ADD_FAILURE() << "accepted '" << t << "'";
        } catch (const UsageError& e) {
            EXPECT_CONTAINS(e.what(), "'" + std::string(t) + "'");
        }
    }
}
