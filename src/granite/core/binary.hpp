#pragma once
// Little binary buffers for checkpoints: a writer that appends trivially copyable values and
// vectors of them, a reader that checks every read against the buffer's end, and the FNV-1a
// hash used as the checkpoint's checksum and the case file's fingerprint.
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace granite {

struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline std::uint64_t fnv1a(std::string_view bytes, std::uint64_t hash = 14695981039346656037ull) {
  for (unsigned char c : bytes) hash = (hash ^ c) * 1099511628211ull;
  return hash;
}

class BinaryWriter {
 public:
  template <class T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    buffer_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  template <class T>
  void put(const std::vector<T>& values) {
    static_assert(std::is_trivially_copyable_v<T>);
    put<std::uint64_t>(values.size());
    buffer_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
  }
  void put(const std::string& s) {
    put<std::uint64_t>(s.size());
    buffer_.append(s);
  }
  // Bytes as they are (a part of a section whose header was put before).
  void append(std::string_view bytes) { buffer_.append(bytes); }
  // A string put as put(std::string) does, written in place: begin_string's offset to
  // end_string, which sets its size to what was put in between.
  std::size_t begin_string() {
    put<std::uint64_t>(0);
    return buffer_.size();
  }
  void end_string(std::size_t begun) {
    const std::uint64_t size = buffer_.size() - begun;
    std::memcpy(buffer_.data() + begun - sizeof size, &size, sizeof size);
  }
  // Room for `more` bytes beyond those put (pages not written are not resident).
  void reserve(std::size_t more) { buffer_.reserve(buffer_.size() + more); }
  void clear() { buffer_.clear(); }
  const std::string& bytes() const { return buffer_; }

 private:
  std::string buffer_;
};

class BinaryReader {
 public:
  explicit BinaryReader(std::string_view bytes) : bytes_(bytes) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T value;
    std::memcpy(&value, take(sizeof(T)), sizeof(T));
    return value;
  }
  template <class T>
  void get(std::vector<T>& values) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto n = get<std::uint64_t>();
    if (n > bytes_.size() / std::max<std::size_t>(sizeof(T), 1)) throw CheckpointError("checkpoint is truncated or corrupt");
    values.resize(n);
    if (n) std::memcpy(values.data(), take(n * sizeof(T)), n * sizeof(T));
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    if (n > bytes_.size()) throw CheckpointError("checkpoint is truncated or corrupt");
    return std::string(take(n), n);
  }
  bool done() const { return offset_ == bytes_.size(); }

 private:
  const char* take(std::size_t n) {
    if (bytes_.size() - offset_ < n) throw CheckpointError("checkpoint is truncated or corrupt");
    const char* p = bytes_.data() + offset_;
    offset_ += n;
    return p;
  }
  std::string_view bytes_;
  std::size_t offset_ = 0;
};

}  // namespace granite
