// AtomicFile (issue 17, items 1-3 and 9): whole or absent, unique temporaries, special targets
// written in place, symbolic links followed, stale temporaries of dead tasks removed.
#include "cache/AtomicFile.h"
#include "core/Errors.h"
#include "io/AtomicFileBuffer.h"

#include "TestDir.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <utime.h>

#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace {

using aniso::AtomicFile;

void writeAll(const std::string& path, const std::string& text) {
    AtomicFile out(path);
    out.write(text.data(), text.size());
    out.commit();
}

bool isTemporary(const std::string& name) { return name.find(".tmp.") != std::string::npos; }

/// A PID that no process has now: a child that has exited and been reaped.
pid_t deadPid() {
    const pid_t pid = ::fork();
    if (pid == 0) ::_exit(0);
    ::waitpid(pid, nullptr, 0);
    return pid;
}

/// The temporary name AtomicFile would give `name` now, with `pid` in place of ours.
std::string temporaryNameFor(const std::string& folder, const std::string& name, pid_t pid) {
    AtomicFile probe(folder + "/" + name);
    std::string t = std::filesystem::path(probe.tempPath()).filename().string();
    // .<name>.tmp.<host>.<ns>.<pid>.<random>: replace the pid field.
    const std::size_t randomDot = t.rfind('.'), pidDot = t.rfind('.', randomDot - 1);
    return t.substr(0, pidDot + 1) + std::to_string(pid) + t.substr(randomDot);
}

void makeOld(const std::string& path) {
    const std::time_t old = std::time(nullptr) - 3600;
    utimbuf times{old, old};
    ::utime(path.c_str(), &times);
}

}  // namespace

using AtomicFileTest = TestDir;

TEST_F(AtomicFileTest, CommitReplacesTheTargetAndLeavesNoTemporary) {
    writeText(file("a.txt"), "old");
    writeAll(file("a.txt"), "new contents");
    EXPECT_EQ(readBytes(file("a.txt")), "new contents");
    EXPECT_EQ(listing(), std::vector<std::string>{"a.txt"});
}

TEST_F(AtomicFileTest, WithoutCommitTheTargetIsUntouchedAndTheTemporaryRemoved) {
    writeText(file("a.txt"), "old");
    {
        AtomicFile out(file("a.txt"));
        out.write("half", 4);
        EXPECT_TRUE(std::filesystem::exists(out.tempPath()));
    }
    EXPECT_EQ(readBytes(file("a.txt")), "old");
    EXPECT_EQ(listing(), std::vector<std::string>{"a.txt"});
}

// sync() flushes without publishing: the target keeps its old bytes until commit(), and what
// is written after a sync still reaches the target (commit flushes it again).
TEST_F(AtomicFileTest, SyncFlushesWithoutPublishingAndLaterWritesStillCount) {
    writeText(file("a.txt"), "old");
    {
        AtomicFile out(file("a.txt"));
        out.write("first ", 6);
        out.sync();
        out.sync();
        EXPECT_EQ(readBytes(file("a.txt")), "old");
        EXPECT_EQ(readBytes(out.tempPath()), "first ");
        out.write("second", 6);
        out.commit();
    }
    EXPECT_EQ(readBytes(file("a.txt")), "first second");
    EXPECT_EQ(listing(), std::vector<std::string>{"a.txt"});
    {
        AtomicFile out(file("a.txt"));  // synced, never committed: removed, the target kept
        out.write("third", 5);
        out.sync();
    }
    EXPECT_EQ(readBytes(file("a.txt")), "first second");
    EXPECT_EQ(listing(), std::vector<std::string>{"a.txt"});
}

TEST_F(AtomicFileTest, ACommitThatLeavesTheFolderSyncToTheCallerStillPublishes) {
    // job/MeshFrame.cc renames a frame's files with FolderSync::Later, then syncs each folder
    // once: the file is in place at commit, and targetFolder() names where the rename went
    // (the symbolic link's target's folder, not the link's).
    writeText(file("a.txt"), "old");
    std::filesystem::create_directories(dir / "real");
    std::filesystem::create_symlink("real/t.txt", dir / "link.txt");
    {
        AtomicFile out(file("a.txt"));
        AtomicFile linked(file("link.txt"));
        out.write("new", 3);
        linked.write("through the link", 16);
        out.commit(AtomicFile::FolderSync::Later);
        linked.commit(AtomicFile::FolderSync::Later);
        EXPECT_EQ(readBytes(file("a.txt")), "new");
        EXPECT_EQ(readBytes(file("real/t.txt")), "through the link");
        EXPECT_EQ(std::filesystem::path(out.targetFolder()).lexically_normal(), dir.lexically_normal());
        EXPECT_EQ(std::filesystem::path(linked.targetFolder()).lexically_normal(), (dir / "real").lexically_normal());
        aniso::syncFolder(out.targetFolder());
        aniso::syncFolder(linked.targetFolder());
    }
    EXPECT_EQ(listing(), (std::vector<std::string>{"a.txt", "link.txt", "real"}));
    EXPECT_TRUE(std::filesystem::is_symlink(dir / "link.txt"));
    aniso::syncFolder(file("missing"));  // a hint: a folder that is not there is ignored
    AtomicFile device("/dev/null");
    EXPECT_EQ(device.targetFolder(), "");  // written in place: no rename, no folder
}

TEST_F(AtomicFileTest, TemporariesAreUniqueHiddenAndCreatedExclusively) {
    std::set<std::string> names;
    std::vector<std::unique_ptr<AtomicFile>> open;
    for (int i = 0; i < 50; ++i) {
        open.push_back(std::make_unique<AtomicFile>(file("same.obj")));
        const std::string name = std::filesystem::path(open.back()->tempPath()).filename().string();
        EXPECT_EQ(name.rfind(".same.obj.tmp.", 0), 0u) << name;
        EXPECT_EQ(name.size() - name.rfind('.') - 1, 16u) << name;  // 16 random hex digits
        EXPECT_TRUE(std::filesystem::exists(open.back()->tempPath()));
        names.insert(name);
    }
    EXPECT_EQ(names.size(), 50u);
}

TEST_F(AtomicFileTest, AFileSizeLimitFailsTheWriteAndLeavesNothing) {
    // In a child: RLIMIT_FSIZE (as a quota would) with SIGXFSZ ignored, as the programs do.
    const std::string target = file("big.bin");
    const pid_t pid = ::fork();
    if (pid == 0) {
        ::signal(SIGXFSZ, SIG_IGN);
        rlimit limit{4096, 4096};
        ::setrlimit(RLIMIT_FSIZE, &limit);
        const std::string bytes(10000, 'x');
        try {
            AtomicFile out(target);
            out.write(bytes.data(), bytes.size());
            out.commit();
        } catch (const aniso::OutputError& e) {
            ::_exit(std::string(e.what()).find("File too large") != std::string::npos ? 42 : 43);
        }
        ::_exit(0);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 42) << "the write past the limit must throw OutputError naming the reason";
    EXPECT_TRUE(listing().empty()) << "neither the target nor a temporary may be left";
}

TEST_F(AtomicFileTest, AFifoIsWrittenInPlaceAndStaysAFifo) {
    const std::string fifo = file("pipe");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    std::string got;
    std::thread reader([&] {
        std::ifstream in(fifo, std::ios::binary);
        got.assign(std::istreambuf_iterator<char>(in), {});
    });
    {
        AtomicFile out(fifo);
        EXPECT_TRUE(out.direct());
        out.write("through the pipe", 16);
        out.commit();
    }
    reader.join();
    EXPECT_EQ(got, "through the pipe");
    struct stat st;
    ASSERT_EQ(::stat(fifo.c_str(), &st), 0);
    EXPECT_TRUE(S_ISFIFO(st.st_mode));
}

TEST_F(AtomicFileTest, ADeviceIsWrittenInPlace) {
    AtomicFile out("/dev/null");
    EXPECT_TRUE(out.direct());
    EXPECT_EQ(out.tempPath(), "/dev/null");
    out.write("x", 1);
    out.commit();
    struct stat st;
    ASSERT_EQ(::stat("/dev/null", &st), 0);
    EXPECT_TRUE(S_ISCHR(st.st_mode));
}

TEST_F(AtomicFileTest, ASymbolicLinkIsFollowedAndKept) {
    std::filesystem::create_directories(dir / "real");
    writeText(file("real/t.txt"), "old");
    std::filesystem::create_symlink("real/t.txt", dir / "link.txt");
    std::filesystem::create_symlink("link.txt", dir / "link2.txt");   // a chain
    std::filesystem::create_symlink("real/new.txt", dir / "dangling.txt");
    writeAll(file("link2.txt"), "through two links");
    writeAll(file("dangling.txt"), "created");
    EXPECT_TRUE(std::filesystem::is_symlink(dir / "link.txt"));
    EXPECT_TRUE(std::filesystem::is_symlink(dir / "link2.txt"));
    EXPECT_TRUE(std::filesystem::is_symlink(dir / "dangling.txt"));
    EXPECT_EQ(readBytes(file("real/t.txt")), "through two links");
    EXPECT_EQ(readBytes(file("real/new.txt")), "created");
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
        EXPECT_FALSE(isTemporary(e.path().filename().string())) << e.path();
}

TEST_F(AtomicFileTest, ASymbolicLinkLoopAndAFolderAreClearErrors) {
    std::filesystem::create_symlink("b", dir / "a");
    std::filesystem::create_symlink("a", dir / "b");
    EXPECT_CONTAINS(thrownMessage<aniso::OutputError>([&] { AtomicFile out(file("a")); }), "symbolic links");
    std::filesystem::create_directories(dir / "folder");
    EXPECT_CONTAINS(thrownMessage<aniso::OutputError>([&] { AtomicFile out(file("folder")); }), "is a folder");
    EXPECT_CONTAINS(thrownMessage<aniso::OutputError>([&] { AtomicFile out(file("missing/x")); }),
                    "cannot create a temporary file");
}

TEST_F(AtomicFileTest, StaleTemporariesOfDeadTasksAreRemovedOthersKept) {
    const std::string dead = temporaryNameFor(dir.string(), "o.obj", deadPid());
    const std::string live = temporaryNameFor(dir.string(), "o.obj", ::getppid());  // alive: our parent
    std::string otherHost = dead;
    otherHost.replace(otherHost.find(".tmp.") + 5, 0, "x");  // another host's name
    const std::string notOurs = ".o.obj.tmp.notes";
    for (const std::string& n : {dead, live, otherHost, notOurs}) {
        writeText(file(n), "partial");
        makeOld(file(n));
    }
    const std::string recent = temporaryNameFor(dir.string(), "p.obj", deadPid());
    writeText(file(recent), "partial");  // changed now: not older than the run
    EXPECT_EQ(aniso::removeStaleTemporaries(dir.string(), std::time(nullptr) - 60), 1u);
    const std::vector<std::string> left = listing();
    auto has = [&](const std::string& n) { return std::find(left.begin(), left.end(), n) != left.end(); };
    EXPECT_FALSE(has(dead));
    EXPECT_TRUE(has(live));
    EXPECT_TRUE(has(otherHost));
    EXPECT_TRUE(has(notOurs));
    EXPECT_TRUE(has(recent));
}

// AtomicFileBuffer (a seekable streambuf over AtomicFile::writeAt, as the .vdb writer streams
// through): the same bytes as a std::stringstream given the same writes and seeks back, with a
// buffer (5 bytes) far smaller than the writes; a target written in place refuses it.
TEST_F(AtomicFileTest, AStreamBufferWithSeeksGivesTheBytesOfAStringStream) {
    const auto writes = [](std::ostream& os) {
        os.write("header----", 10);
        for (int i = 0; i < 200; ++i) os << "line " << i << '\n';
        const std::streampos end = os.tellp();
        os.seekp(6);
        os.write("ABCD", 4);  // fill in the header, as OpenVDB fills in the grids' offsets
        os.seekp(end);
        os << "tail";
    };
    std::stringstream reference;
    writes(reference);
    {
        AtomicFile out(file("s.bin"));
        aniso::AtomicFileBuffer buffer(out, 5);
        std::ostream os(&buffer);
        writes(os);
        buffer.finish();
        EXPECT_TRUE(bool(os));
        EXPECT_EQ(buffer.size(), reference.str().size());
        out.commit();
    }
    EXPECT_EQ(readBytes(file("s.bin")), reference.str());
    AtomicFile device("/dev/null");
    EXPECT_THROW(aniso::AtomicFileBuffer{device}, std::logic_error);
    EXPECT_THROW(device.writeAt(0, "x", 1), std::logic_error);
}
