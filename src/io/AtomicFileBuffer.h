// A seekable std::streambuf that writes an AtomicFile through a buffer of its own, so a format
// whose writer takes a std::ostream and seeks back (OpenVDB's Archive::write fills in the grids'
// offsets) streams to the file instead of building the whole file in memory first.
#pragma once

#include "io/AtomicFile.h"

#include <cstddef>
#include <exception>
#include <streambuf>
#include <vector>

namespace aniso {

class AtomicFileBuffer : public std::streambuf {
public:
    /// Writes `file` (not a direct() target: it must be seekable) from byte 0, holding at most
    /// `bufferBytes` before they go to the file.
    explicit AtomicFileBuffer(AtomicFile& file, std::size_t bufferBytes = std::size_t(1) << 20);
    /// Writes what is buffered; rethrows the first error the file gave (OutputError), which
    /// the stream only saw as a failed write. Call it once the stream is done.
    void finish();
    /// The file's size so far (its end, buffered bytes included), bytes.
    std::size_t size() const;

protected:
    std::streamsize xsputn(const char* s, std::streamsize n) override;
    int_type overflow(int_type c) override;
    pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode which) override;
    pos_type seekpos(pos_type pos, std::ios_base::openmode which) override;
    int sync() override;

private:
    bool flushBuffer();  ///< false (and the error kept) when the file refused the bytes

    AtomicFile& mFile;
    std::vector<char> mBuffer;
    std::size_t mBufferStart = 0;  ///< the file offset of mBuffer[0]
    std::size_t mPos = 0;          ///< the write position, file offset
    std::size_t mEnd = 0;          ///< the file's size, buffered bytes included
    std::exception_ptr mError;
};

}  // namespace aniso
