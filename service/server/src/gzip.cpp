#include "tessera/server/gzip.hpp"

#include <fmt/format.h>
#include <zlib.h>

#include <memory>
#include <stdexcept>

#include "tessera/server/api_error.hpp"

namespace tessera::server {

namespace {

// windowBits 15, plus 16: a gzip header and trailer, not a zlib one.
constexpr int gzip_window = 15 + 16;
constexpr std::size_t chunk = 64 * 1024;

}  // namespace

std::string gzip(std::string_view data) {
    z_stream stream{};
    if (deflateInit2(&stream, Z_DEFAULT_COMPRESSION, Z_DEFLATED, gzip_window, 8,
                     Z_DEFAULT_STRATEGY) != Z_OK) {
        throw std::runtime_error("gzip: deflateInit2 failed");
    }
    const std::unique_ptr<z_stream, int (*)(z_stream*)> end(&stream, deflateEnd);
    std::string out(deflateBound(&stream, static_cast<uLong>(data.size())), '\0');
    stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
    stream.avail_in = static_cast<uInt>(data.size());
    stream.next_out = reinterpret_cast<Bytef*>(out.data());
    stream.avail_out = static_cast<uInt>(out.size());
    if (deflate(&stream, Z_FINISH) != Z_STREAM_END) {
        throw std::runtime_error("gzip: deflate did not finish within its bound");
    }
    out.resize(stream.total_out);
    return out;
}

std::string gunzip(std::string_view data, std::size_t limit) {
    z_stream stream{};
    if (inflateInit2(&stream, gzip_window) != Z_OK) {
        throw std::runtime_error("gunzip: inflateInit2 failed");
    }
    const std::unique_ptr<z_stream, int (*)(z_stream*)> end(&stream, inflateEnd);
    stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
    stream.avail_in = static_cast<uInt>(data.size());
    std::string out;
    for (;;) {
        const std::size_t had = out.size();
        out.resize(had + chunk);
        stream.next_out = reinterpret_cast<Bytef*>(out.data() + had);
        stream.avail_out = static_cast<uInt>(chunk);
        const int status = inflate(&stream, Z_NO_FLUSH);
        out.resize(stream.total_out);
        if (out.size() > limit) {
            throw ApiError(ApiCode::invalid_argument,
                           fmt::format("body: gzip of more than the limit of {} bytes", limit));
        }
        if (status == Z_STREAM_END) break;
        if (status != Z_OK || (stream.avail_in == 0 && stream.avail_out != 0)) {
            throw ApiError(ApiCode::invalid_argument,
                           fmt::format("body: Content-Encoding gzip, but not a whole gzip "
                                       "stream ({})",
                                       stream.msg ? stream.msg : "truncated"));
        }
    }
    if (stream.avail_in != 0) {
        throw ApiError(ApiCode::invalid_argument, "body: bytes after the end of its gzip stream");
    }
    return out;
}

}  // namespace tessera::server
