// Little-endian integers at unaligned places in byte buffers, for headers
// and payload tables that must read the same on every host.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace tessera::composite::bytes {

template <typename T>
inline void store_le(std::uint8_t* at, T value) {
    for (std::size_t i = 0; i < sizeof(T); ++i) {
        at[i] = static_cast<std::uint8_t>(value >> (8 * i));
    }
}

template <typename T>
inline T load_le(const std::uint8_t* at) {
    T value = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
        value = static_cast<T>(value | static_cast<T>(T{at[i]} << (8 * i)));
    }
    return value;
}

template <typename T>
inline void append_le(std::vector<std::uint8_t>& out, T value) {
    const std::size_t at = out.size();
    out.resize(at + sizeof(T));
    store_le(out.data() + at, value);
}

}  // namespace tessera::composite::bytes
