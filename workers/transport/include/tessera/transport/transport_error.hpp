// Bad input from the network: a message that is malformed, too large, of
// an unexpected type, or that does not match what the receiver expects.
#pragma once

#include <stdexcept>

namespace tessera::transport {

// what() names the function, what came and what was expected. A receiver's
// loop logs it and goes on; the socket stays usable.
class TransportError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace tessera::transport
