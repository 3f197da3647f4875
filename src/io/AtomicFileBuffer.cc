#include "io/AtomicFileBuffer.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace aniso {

AtomicFileBuffer::AtomicFileBuffer(AtomicFile& file, std::size_t bufferBytes) : mFile(file) {
    if (file.direct()) throw std::logic_error(file.finalPath() + ": AtomicFileBuffer needs a seekable file");
    mBuffer.reserve(std::max<std::size_t>(bufferBytes, 1));
}

bool AtomicFileBuffer::flushBuffer() {
    if (mError) return false;
    try {
        if (!mBuffer.empty()) {
            mFile.writeAt(mBufferStart, mBuffer.data(), mBuffer.size());
            mFile.startWriteBack(mBufferStart, mBuffer.size());  // the later fsync finds less to write
        }
    } catch (...) {
        mError = std::current_exception();
        return false;
    }
    mBuffer.clear();
    mBufferStart = mPos;
    return true;
}

std::streamsize AtomicFileBuffer::xsputn(const char* s, std::streamsize n) {
    std::size_t left = std::size_t(n);
    while (left > 0) {
        if (mBuffer.size() == mBuffer.capacity() && !flushBuffer()) return std::streamsize(std::size_t(n) - left);
        const std::size_t take = std::min(left, mBuffer.capacity() - mBuffer.size());
        mBuffer.insert(mBuffer.end(), s, s + take);
        s += take, left -= take, mPos += take;
        mEnd = std::max(mEnd, mPos);
    }
    return n;
}

AtomicFileBuffer::int_type AtomicFileBuffer::overflow(int_type c) {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    const char ch = traits_type::to_char_type(c);
    return xsputn(&ch, 1) == 1 ? c : traits_type::eof();
}

AtomicFileBuffer::pos_type AtomicFileBuffer::seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) {
    const off_type base = dir == std::ios_base::beg ? 0 : dir == std::ios_base::cur ? off_type(mPos) : off_type(mEnd);
    if (base + off < 0 || base + off > off_type(mEnd)) return pos_type(off_type(-1));
    if (std::size_t(base + off) != mPos) {  // a seek (not tellp): the buffered bytes go first
        if (!flushBuffer()) return pos_type(off_type(-1));
        mPos = mBufferStart = std::size_t(base + off);
    }
    return pos_type(off_type(mPos));
}

AtomicFileBuffer::pos_type AtomicFileBuffer::seekpos(pos_type pos, std::ios_base::openmode which) {
    return seekoff(off_type(pos), std::ios_base::beg, which);
}

int AtomicFileBuffer::sync() { return flushBuffer() ? 0 : -1; }

void AtomicFileBuffer::finish() {
    flushBuffer();
    if (mError) std::rethrow_exception(mError);
}

std::size_t AtomicFileBuffer::size() const { return mEnd; }

}  // namespace aniso
