#pragma once
// A message-based instrument connection: what the SCPI layer needs from
// USBTMC (or from any other message transport a user brings).
#include <string>
#include <string_view>

namespace dtof::drivers {

class scpi_port {
  public:
    virtual ~scpi_port() = default;
    /// Sends one program message; a terminating '\n' is added when missing.
    virtual void write(std::string_view message) = 0;
    /// Receives one response message, its trailing "\n" / "\r\n" removed.
    virtual std::string read() = 0;
    virtual std::string query(std::string_view message) {
        write(message);
        return read();
    }
    virtual std::string describe() const = 0;
};

} // namespace dtof::drivers
