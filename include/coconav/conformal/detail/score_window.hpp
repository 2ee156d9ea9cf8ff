// SPDX-License-Identifier: MIT
#pragma once

/// @file
/// Fixed-capacity ring of the most recent scores, shared by the calibrators.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace coconav {
namespace detail {

/// Ring buffer of the last `capacity` pushed values. Storage is allocated once by the
/// constructor; push/read never allocate.
class ScoreWindow {
 public:
  ScoreWindow() = default;
  explicit ScoreWindow(std::size_t capacity) : data_(capacity, 0.0) {}

  std::size_t capacity() const noexcept { return data_.size(); }
  std::size_t size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }

  /// Appends v, overwriting the oldest value when full. No-op for a zero-capacity window.
  void push(double v) noexcept {
    if (data_.empty()) return;
    data_[head_] = v;
    head_ = head_ + 1 == data_.size() ? 0 : head_ + 1;
    if (size_ < data_.size()) ++size_;
  }

  /// The value pushed `lag` pushes ago (lag 0 = newest); precondition lag < size().
  double newest(std::size_t lag) const noexcept {
    const std::size_t n = data_.size();
    return data_[(head_ + n - 1 - lag) % n];
  }

  /// max - min over the newest min(n, size()) values; 0 when empty. Linear in n.
  double range(std::size_t n) const noexcept {
    n = std::min(n, size_);
    if (n == 0) return 0.0;
    double lo = newest(0);
    double hi = lo;
    for (std::size_t i = 1; i < n; ++i) {
      const double v = newest(i);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    return hi - lo;
  }

  /// Copies the newest min(n, size()) values into out (oldest first) and returns the count.
  /// Precondition: out holds at least that many values.
  std::size_t copy_newest(std::size_t n, double* out) const noexcept {
    n = std::min(n, size_);
    const std::size_t cap = data_.size();
    // The newest n values end just before head_; they wrap at most once.
    const std::size_t start = (head_ + cap - n) % (cap == 0 ? 1 : cap);
    const std::size_t first = std::min(n, cap - start);
    std::copy(data_.begin() + static_cast<std::ptrdiff_t>(start),
              data_.begin() + static_cast<std::ptrdiff_t>(start + first), out);
    std::copy(data_.begin(), data_.begin() + static_cast<std::ptrdiff_t>(n - first), out + first);
    return n;
  }

  void clear() noexcept {
    head_ = 0;
    size_ = 0;
  }

 private:
  std::vector<double> data_;
  std::size_t head_ = 0;  // next write position
  std::size_t size_ = 0;
};

}  // namespace detail
}  // namespace coconav
