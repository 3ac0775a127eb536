// gzip (RFC 1952) of a message body, for the Connect protocol's
// Content-Encoding and Accept-Encoding.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace tessera::server {

std::string gzip(std::string_view data);

// Throws ApiError invalid_argument when `data` is no whole gzip stream, or
// when what it holds would exceed `limit` bytes (a small body that inflates
// without bound is refused as the body it stands for would be).
std::string gunzip(std::string_view data, std::size_t limit);

}  // namespace tessera::server
