#pragma once
// Native-byte-order binary records with FNV-1a checksums: what the build checkpoint and the
// refinement checkpoint write and read. (Private to the mdp layer, cpp/src/mdp.)
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "cgopt/core/file_writes.hpp"

#include "fnv1a.hpp"

namespace cgopt::detail {

template <class T>
inline void put(std::string& buf, const T& v) {
  buf.append(reinterpret_cast<const char*>(&v), sizeof v);
}
template <class T>
inline void put_range(std::string& buf, const std::vector<T>& v, std::size_t begin, std::size_t n) {
  buf.append(reinterpret_cast<const char*>(v.data() + begin), n * sizeof(T));
}

/// Sequential reads with a running checksum; false when the file ends first.
class Input {
 public:
  explicit Input(const std::string& path) : in_(path, std::ios::binary) {
    if (in_) {
      in_.seekg(0, std::ios::end);
      size_ = static_cast<std::uint64_t>(in_.tellg());
      in_.seekg(0);
    }
  }
  bool is_open() const { return static_cast<bool>(in_); }
  std::uint64_t size() const { return size_; }
  std::uint64_t position() const { return pos_; }
  std::uint64_t left() const { return size_ - pos_; }
  void restart_sum() { sum_ = detail::Fnv1a{}; }
  std::uint64_t sum() const { return sum_.h; }
  bool read(void* data, std::size_t n) {
    if (n > left()) return false;
    in_.read(static_cast<char*>(data), static_cast<std::streamsize>(n));
    if (!in_) return false;
    sum_.add(data, n);
    pos_ += n;
    return true;
  }
  template <class T>
  bool value(T& v) {
    return read(&v, sizeof v);
  }
  template <class T>
  bool array(std::vector<T>& v, std::size_t n) {
    if (n > left() / sizeof(T)) return false;  // before allocating: the file holds no more
    v.resize(n);
    return read(v.data(), n * sizeof(T));
  }

 private:
  std::ifstream in_;
  std::uint64_t size_ = 0, pos_ = 0;
  detail::Fnv1a sum_;
};

/// Writes through an AtomicFile (file_writes.hpp), summing every byte; finish() appends the sum
/// and renames the file into place.
class ChecksummedWriter {
 public:
  explicit ChecksummedWriter(const std::string& path) : file_(path) {}
  void write(const void* data, std::size_t n) {
    file_.write(data, n);
    sum_.add(data, n);
  }
  template <class T>
  void value(const T& v) {
    write(&v, sizeof v);
  }
  template <class T>
  void array(const std::vector<T>& v) {
    write(v.data(), v.size() * sizeof(T));
  }
  /// u64 length, then the text.
  void text(const std::string& t) {
    value(static_cast<std::uint64_t>(t.size()));
    write(t.data(), t.size());
  }
  void finish() {
    const std::uint64_t checksum = sum_.h;
    file_.write(&checksum, sizeof checksum);
    file_.commit();
  }

 private:
  AtomicFile file_;
  Fnv1a sum_;
};

}  // namespace cgopt::detail
