// One plane of a frame part, as frame_transfer.cpp's layouts send and
// receive it: the region of interest of a buffer of viewport rows, encoded
// with a codec (raw pixels alone), lent where it lies when it can be.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tessera/transport/frame_transfer.hpp"

namespace tessera::transport::detail {

std::string describe(const composite::PixelViewport& v);

// Throws TransportError, "decode_frame: " and `what`.
[[noreturn]] void fail(const std::string& what);

bool full_rows(const composite::PixelViewport& roi, const composite::PixelViewport& viewport);

// Appends the payload of `roi` of `buffer` (rows of `viewport`) encoded
// with `spec`, and fills `transfer`. `owner`, when set, is what `buffer`
// belongs to: a raw plane of whole rows is then sent from it without a
// copy.
void encode_plane(const composite::CodecSpec& spec, composite::PlaneFormat format,
                  const std::uint8_t* buffer, const composite::PixelViewport& roi,
                  const composite::PixelViewport& viewport,
                  const std::shared_ptr<const void>* owner, v1::PlaneTransfer& transfer,
                  std::vector<zmq::message_t>& payloads);

// Decodes `payload` into `roi` of `buffer` (rows of `viewport`), after
// checking it against `transfer` and the shape; fails naming `plane`.
void decode_plane(const char* plane, const v1::PlaneTransfer& transfer,
                  composite::PlaneFormat format, const zmq::message_t& payload,
                  std::uint8_t* buffer, const composite::PixelViewport& roi,
                  const composite::PixelViewport& viewport);

// Whether a plane can be lent to the image as it lies in its payload: raw,
// every pixel of the frame, exactly its size and aligned for its values. A
// plane that is not is copied, and decode_plane names what is wrong with it.
bool lendable(const v1::PlaneTransfer& transfer, composite::PlaneFormat format,
              const zmq::message_t& payload, const composite::PixelViewport& roi,
              const composite::PixelViewport& viewport, std::size_t alignment);

}  // namespace tessera::transport::detail
