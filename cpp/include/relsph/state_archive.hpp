#pragma once
/// A byte archive of an event's state, for checkpoints (SimulationBase::save_state/load_state).
///
/// One function writes and reads: `archive.io(x)` appends x (Writer) or overwrites x from the
/// bytes (Reader), so a class lists its state once, in one `serialize(Archive&)` member. Handled:
/// trivially copyable values (raw bytes), std::string, std::vector of anything handled,
/// std::optional, and classes with a `serialize` member. The bytes are native (same machine
/// type and build: a checkpoint is resumed by the build that wrote it; the header checks it).
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "relsph/error.hpp"

namespace relsph {

class StateWriter {
 public:
  static constexpr bool reading = false;
  template <class T>
  void io(const T& x) {
    if constexpr (std::is_trivially_copyable_v<T>) {
      raw(&x, sizeof(T));
    } else {
      const_cast<T&>(x).serialize(*this);
    }
  }
  void io(const std::string& s) {
    io(static_cast<std::uint64_t>(s.size()));
    raw(s.data(), s.size());
  }
  template <class T, class A>
  void io(const std::vector<T, A>& v) {
    io(static_cast<std::uint64_t>(v.size()));
    if constexpr (std::is_trivially_copyable_v<T>) {
      raw(v.data(), v.size() * sizeof(T));
    } else {
      for (const T& x : v) io(x);
    }
  }
  template <class T>
  void io(const std::optional<T>& o) {
    io(o.has_value());
    if (o) io(*o);
  }
  const std::string& bytes() const { return bytes_; }

 private:
  void raw(const void* p, std::size_t n) { bytes_.append(static_cast<const char*>(p), n); }
  std::string bytes_;
};

class StateReader {
 public:
  static constexpr bool reading = true;
  StateReader(const char* data, std::size_t size) : data_(data), size_(size) {}
  template <class T>
  void io(T& x) {
    if constexpr (std::is_trivially_copyable_v<T>) {
      raw(&x, sizeof(T));
    } else {
      x.serialize(*this);
    }
  }
  void io(std::string& s) {
    s.resize(length(1));
    raw(s.data(), s.size());
  }
  template <class T, class A>
  void io(std::vector<T, A>& v) {
    v.resize(length(std::is_trivially_copyable_v<T> ? sizeof(T) : 1));
    if constexpr (std::is_trivially_copyable_v<T>) {
      raw(v.data(), v.size() * sizeof(T));
    } else {
      for (T& x : v) io(x);
    }
  }
  template <class T>
  void io(std::optional<T>& o) {
    bool present = false;
    io(present);
    if (!present) {
      o.reset();
      return;
    }
    if (!o) o.emplace();
    io(*o);
  }
  bool done() const { return at_ == size_; }

 private:
  std::size_t length(std::size_t element_bytes) {
    std::uint64_t n = 0;
    io(n);
    if (n > (size_ - at_) / element_bytes) throw Error("checkpoint: the saved state is truncated or corrupt");
    return static_cast<std::size_t>(n);
  }
  void raw(void* p, std::size_t n) {
    if (n > size_ - at_) throw Error("checkpoint: the saved state is truncated or corrupt");
    if (n) std::memcpy(p, data_ + at_, n);
    at_ += n;
  }
  const char* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

}  // namespace relsph
