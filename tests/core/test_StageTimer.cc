// StageTimer: seconds add up per stage, and every stage records the process's peak resident
// memory at its end (the high-water mark: never lower for a later stage, the largest kept), for
// its first run and for a later run only if that run raised the peak.
#include "core/ResourceUsage.h"
#include "core/StageTimer.h"

#include <gtest/gtest.h>

#include <cstring>
#include <memory>

using namespace aniso;

TEST(StageTimer, EachStageRecordsThePeakAtItsEndAndItNeverFalls) {
    StageTimer t;
    { auto s = t.scope("small"); }
    {
        auto s = t.scope("big");
        // Enough touched bytes to lift the high-water mark 64 MiB above what it was (whatever an
        // earlier test in this process reached and freed).
        const double lift = peakMemoryMiB() - currentMemoryMiB() + 64.0;
        const std::size_t bytes = std::size_t(lift * 1024 * 1024);
        std::unique_ptr<char[]> block(new char[bytes]);
        std::memset(block.get(), 1, bytes);
        EXPECT_EQ(block[bytes - 1], 1);
    }
    { auto s = t.scope("after"); }
    ASSERT_EQ(t.stages().size(), 3u);
    const double small = t.peakMiB("small"), big = t.peakMiB("big"), after = t.peakMiB("after");
    EXPECT_GT(small, 0.0);
    EXPECT_GE(big - small, 60.0) << "the 64 MiB stage raised the peak by " << big - small << " MiB";
    EXPECT_GE(after, big);  // a high-water mark: the block is freed, the peak stays
    EXPECT_LE(after, peakMemoryMiB());
    EXPECT_EQ(t.peakMiB("unknown"), 0.0);
}

namespace {
/// Touches enough bytes to lift the process's high-water mark `above` MiB over what it was.
void liftPeak(double above) {
    const double lift = peakMemoryMiB() - currentMemoryMiB() + above;
    const std::size_t bytes = std::size_t(lift * 1024 * 1024);
    std::unique_ptr<char[]> block(new char[bytes]);
    std::memset(block.get(), 1, bytes);
    EXPECT_EQ(block[bytes - 1], 1);
}
}  // namespace

TEST(StageTimer, AStageRunAgainAfterAnotherRaisedThePeakKeepsItsOwnFigure) {
    // The pipeline's order: "mesh", then "smooth mesh" (the peak), then "mesh" again (moving the
    // mesh to world units): "mesh" must not show the smoothing's peak, and the first stage in
    // the table that reaches the run's peak is the one that set it.
    StageTimer t;
    { auto s = t.scope("mesh"); }
    { auto s = t.scope("smooth mesh"); liftPeak(64.0); }
    { auto s = t.scope("mesh"); }
    { auto s = t.scope("mesh"); liftPeak(32.0); }  // a later run that raises the peak counts
    const double smooth = t.peakMiB("smooth mesh");
    ASSERT_EQ(t.stages().size(), 2u);
    EXPECT_GE(t.peakMiB("mesh"), smooth + 30.0);
    StageTimer u;
    { auto s = u.scope("mesh"); }
    const double meshBefore = u.peakMiB("mesh");
    { auto s = u.scope("smooth mesh"); liftPeak(64.0); }
    { auto s = u.scope("mesh"); }
    EXPECT_EQ(u.peakMiB("mesh"), meshBefore);
    EXPECT_GE(u.peakMiB("smooth mesh") - meshBefore, 60.0);
    std::string first;  // the first stage of the table at the run's peak
    for (const auto& stage : u.stages())
        if (first.empty() && u.peakMiB(stage.first) >= u.peakMiB("smooth mesh")) first = stage.first;
    EXPECT_EQ(first, "smooth mesh");
}

TEST(StageTimer, RepeatedStagesAddSecondsAndKeepTheLargestPeak) {
    StageTimer t;
    t.add("a", 1.0, 10.0);
    t.add("b", 2.0, 30.0);
    t.add("a", 0.5, 20.0);
    EXPECT_DOUBLE_EQ(t.seconds("a"), 1.5);
    EXPECT_DOUBLE_EQ(t.peakMiB("a"), 20.0);
    StageTimer u;
    u.add("b", 1.0, 5.0);
    u.add("c", 1.0, 7.0);
    t.merge(u);
    EXPECT_DOUBLE_EQ(t.seconds("b"), 3.0);
    EXPECT_DOUBLE_EQ(t.peakMiB("b"), 30.0);
    EXPECT_DOUBLE_EQ(t.peakMiB("c"), 7.0);
    EXPECT_DOUBLE_EQ(t.total(), 5.5);
    EXPECT_NE(t.table().find("MiB peak"), std::string::npos);
}

// A stage run beside the others (on another thread) is listed with its seconds and peak but not
// counted in the total, which stays the wall-clock time of the stages run one after the other.
TEST(StageTimer, OverlappedStagesAreListedButNotInTheTotal) {
    StageTimer t;
    t.add("level set", 2.0, 10.0);
    t.addOverlapped("write obj (overlapped)", 1.5, 12.0);
    t.add("write vdb", 0.5, 20.0);
    EXPECT_DOUBLE_EQ(t.total(), 2.5);
    EXPECT_DOUBLE_EQ(t.seconds("write obj (overlapped)"), 1.5);
    EXPECT_DOUBLE_EQ(t.peakMiB("write obj (overlapped)"), 12.0);
    EXPECT_TRUE(t.overlapped("write obj (overlapped)"));
    EXPECT_FALSE(t.overlapped("write vdb"));
    ASSERT_EQ(t.stages().size(), 3u);
    StageTimer u;
    u.merge(t);
    EXPECT_DOUBLE_EQ(u.total(), 2.5);
    EXPECT_TRUE(u.overlapped("write obj (overlapped)"));
    const std::string table = t.table();
    EXPECT_NE(table.find("beside"), std::string::npos) << table;
    EXPECT_NE(table.find("2.500 s"), std::string::npos) << table;  // the total line
}
