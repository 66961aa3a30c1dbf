// The error of a bad case file or override, thrown by every reader of the case layer.
#pragma once

#include <stdexcept>
#include <string>

namespace greenmps {

/// A bad case file or override. what() is the one-line "FILE:LINE: message".
class CaseError : public std::runtime_error {
 public:
  CaseError(const std::string& file, int line, const std::string& message)
      : std::runtime_error(file + ":" + std::to_string(line) + ": " + message),
        file_(file),
        line_(line),
        message_(message) {}
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  std::string message_;
};

}  // namespace greenmps
