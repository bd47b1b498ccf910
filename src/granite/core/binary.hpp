#pragma once
// Little binary buffers for checkpoints: a writer that appends trivially copyable values and
// vectors of them, a reader that checks every read against the buffer's end, and the FNV-1a
// hash used as the checkpoint's checksum and the case file's fingerprint.
#include <algorithm>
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

// In memory, or (with a Sink) sending its bytes on whenever it holds more than `spill` of them:
// a checkpoint's file is written as it is made (io/checkpoint.hpp), so the writer never holds it
// whole.
class BinaryWriter {
 public:
  // Where a spilling writer's bytes go, in order; `patch` rewrites bytes sent before, at their
  // offset from the first.
  class Sink {
   public:
    virtual ~Sink() = default;
    virtual void write(std::string_view bytes) = 0;
    virtual void patch(std::uint64_t offset, std::string_view bytes) = 0;
  };
  BinaryWriter() = default;
  BinaryWriter(Sink& sink, std::size_t spill) : sink_(&sink), spill_(spill) {}

  template <class T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    append({reinterpret_cast<const char*>(&value), sizeof(T)});
  }
  template <class T>
  void put(const std::vector<T>& values) {
    static_assert(std::is_trivially_copyable_v<T>);
    put<std::uint64_t>(values.size());
    append({reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T)});
  }
  void put(const std::string& s) {
    put<std::uint64_t>(s.size());
    append(s);
  }
  // Bytes as they are (a part of a section whose header was put before).
  void append(std::string_view bytes) {
    if (sink_ && bytes.size() >= spill_) {  // a large array: straight to the sink, not copied
      flush();
      sink_->write(bytes);
      sent_ += bytes.size();
      return;
    }
    buffer_.append(bytes);
    if (sink_ && buffer_.size() >= spill_) flush();
  }
  // A string put as put(std::string) does, written in place: begin_string's offset to
  // end_string, which sets its size to what was put in between.
  std::uint64_t begin_string() {
    put<std::uint64_t>(0);
    return size();
  }
  void end_string(std::uint64_t begun) {
    const std::uint64_t length = size() - begun;
    overwrite(begun - sizeof length, {reinterpret_cast<const char*>(&length), sizeof length});
  }
  void clear() { buffer_.clear(); }
  // Every byte put (a writer without a sink), or those not yet sent.
  const std::string& bytes() const { return buffer_; }
  std::uint64_t size() const { return sent_ + buffer_.size(); }
  // What it holds, to the sink.
  void flush() {
    if (!sink_ || buffer_.empty()) return;
    sink_->write(buffer_);
    sent_ += buffer_.size();
    buffer_.clear();
  }

 private:
  std::string buffer_;
  Sink* sink_ = nullptr;
  std::size_t spill_ = 0;
  std::uint64_t sent_ = 0;  // bytes given to the sink

  void overwrite(std::uint64_t at, std::string_view bytes) {
    std::size_t k = 0;
    if (at < sent_)
      k = static_cast<std::size_t>(std::min<std::uint64_t>(bytes.size(), sent_ - at)), sink_->patch(at, bytes.substr(0, k));
    if (k < bytes.size()) std::memcpy(buffer_.data() + (at + k - sent_), bytes.data() + k, bytes.size() - k);
  }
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
