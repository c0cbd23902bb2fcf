#pragma once
/// The symmetric pair pass over a half neighbour list (each pair once, b > a), with sums whose
/// order does not depend on the number of threads.
///
/// A pass body(lo, hi, acc) visits the rows a in [lo, hi) and adds each pair's contribution to
/// acc[f][a] and acc[f][b] (acc: PairSums, one per field). The rows are cut into chunks fixed by the particle set alone (never by
/// the thread count); each chunk accumulates into a buffer of its own over the index range its
/// pairs reach, [lo, reach] (b > a >= lo), and a particle's sum is the sum of its chunks' values
/// in chunk order. Any number of threads then gives the same bits (docs/validation.md,
/// "Determinism"): threads only decide which chunk runs where. The chunk count is the largest
/// power of two <= kMaxChunks whose buffers fit kBufferBudget values per particle and field; for
/// particles in a spatial order (grids, sph.sort_particles) a chunk reaches only a few kernel
/// lengths beyond its rows, and the buffers are little more than one copy of the outputs.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "relsph/parallel.hpp"
#include "relsph/particles.hpp"

namespace relsph {

/// One output field of a pair pass as its body sees it: indexed by particle, over the index range
/// [first, ...] that the chunk's pairs reach, stored from `values` on (no pointer is ever formed
/// outside the buffer).
class PairSums {
 public:
  PairSums() = default;
  PairSums(double* values, Index first) : values_(values), first_(first) {}
  double& operator[](Index b) const { return values_[b - first_]; }

 private:
  double* values_ = nullptr;
  Index first_ = 0;
};

class PairLoop {
 public:
  static constexpr int kMaxChunks = 64;
  static constexpr int kMaxFields = 30;
  /// Buffer values per particle and field at most (a random particle order makes every chunk
  /// reach the end of the set: then fewer, longer chunks).
  static constexpr double kBufferBudget = 4.0;

  /// The chunks of a half list (CSR: offsets[n + 1], indices); recomputed only when the list
  /// was rebuilt (`builds`) or the size changed.
  template <class Neighbour>
  void plan(Index n, const std::vector<Index>& offsets, const std::vector<Neighbour>& indices, std::int64_t builds) {
    if (builds == builds_ && n == n_) return;
    builds_ = builds, n_ = n;
    // The reach of kMaxChunks base chunks: the highest index a pair of its rows writes to.
    Index base_lo[kMaxChunks + 1], base_reach[kMaxChunks];
    for (int c = 0; c <= kMaxChunks; ++c) base_lo[c] = n * c / kMaxChunks;
#pragma omp parallel for schedule(static) if (n > kParallelMin)
    for (int c = 0; c < kMaxChunks; ++c) {
      Index reach = base_lo[c + 1] - 1;
      for (Index p = offsets[base_lo[c]]; p < offsets[base_lo[c + 1]]; ++p) reach = std::max<Index>(reach, indices[p]);
      base_reach[c] = reach;
    }
    for (int chunks = kMaxChunks; chunks >= 1; chunks /= 2) {
      const int group = kMaxChunks / chunks;
      std::size_t total = 0;
      for (int c = 0; c < chunks; ++c) {
        Index reach = -1;
        for (int g = 0; g < group; ++g) reach = std::max(reach, base_reach[c * group + g]);
        total += static_cast<std::size_t>(reach - base_lo[c * group] + 1);
      }
      if (chunks == 1 || static_cast<double>(total) <= kBufferBudget * static_cast<double>(n)) {
        chunks_ = chunks;
        lo_.assign(chunks + 1, 0), reach_.assign(chunks, 0), offset_.assign(chunks + 1, 0);
        for (int c = 0; c < chunks; ++c) {
          lo_[c] = base_lo[c * group];
          reach_[c] = -1;
          for (int g = 0; g < group; ++g) reach_[c] = std::max(reach_[c], base_reach[c * group + g]);
          offset_[c + 1] = offset_[c] + static_cast<std::size_t>(reach_[c] - lo_[c] + 1);
        }
        lo_[chunks] = n;
        break;
      }
    }
    // The chunks whose pairs reach the rows of chunk r, in chunk order (r itself last).
    sources_.assign(chunks_ + 1, 0);
    source_list_.clear();
    for (int r = 0; r < chunks_; ++r) {
      sources_[r] = static_cast<int>(source_list_.size());
      for (int c = 0; c < r; ++c)
        if (reach_[c] >= lo_[r]) source_list_.push_back(c);
      source_list_.push_back(r);
    }
    sources_[chunks_] = static_cast<int>(source_list_.size());
  }

  /// Forget the plan (the neighbour list was replaced by a restored one).
  void invalidate() { builds_ = -1, n_ = -1; }

  /// Run the pass: out[f] (n values each, f < fields) receive the sums.
  template <class Body>
  void run(Index n, int fields, double* const* out, Body&& body) {
    if (n <= kParallelMin || chunks_ == 1) {
      // One chunk: the body writes straight into the outputs (the same bits as a buffer and a copy).
      PairSums acc[kMaxFields];
      for (int f = 0; f < fields; ++f) {
        std::fill(out[f], out[f] + n, 0.0);
        acc[f] = PairSums(out[f], 0);
      }
      body(Index(0), n, static_cast<const PairSums*>(acc));
      return;
    }
    const std::size_t need = offset_[chunks_] * static_cast<std::size_t>(fields);
    if (buffer_.size() < need) buffer_.resize(need);
    double* buffer = buffer_.data();
#pragma omp parallel
    {
#pragma omp for schedule(dynamic, 1)
      for (int c = 0; c < chunks_; ++c) {
        PairSums acc[kMaxFields];
        for (int f = 0; f < fields; ++f) {
          double* values = chunk_values(buffer, fields, c, f);
          std::fill(values, values + (reach_[c] - lo_[c] + 1), 0.0);
          acc[f] = PairSums(values, lo_[c]);  // acc[f][b] for b in [lo, reach]
        }
        body(lo_[c], lo_[c + 1], static_cast<const PairSums*>(acc));
      }
      // (implicit barrier: every chunk is summed)
#pragma omp for schedule(static)
      for (int r = 0; r < chunks_; ++r)
        for (int f = 0; f < fields; ++f) {
          // out = ((0 + chunk c1) + chunk c2) + ... in chunk order, one vectorised sweep per
          // contributing chunk over the rows it reaches (0 + x = x: a row no chunk before r
          // reaches gets its own chunk's value).
          double* o = out[f];
          std::fill(o + lo_[r], o + lo_[r + 1], 0.0);
          for (int s = sources_[r]; s < sources_[r + 1]; ++s) {
            const int c = source_list_[s];
            // chunk c holds rows [lo_[c], reach_[c]]; rows from lo_[r] >= lo_[c] on
            const double* values = chunk_values(buffer, fields, c, f) + (lo_[r] - lo_[c]);
            const Index end = std::min<Index>(lo_[r + 1], reach_[c] + 1);
            double* orow = o + lo_[r];
            for (Index i = 0; i < end - lo_[r]; ++i) orow[i] += values[i];
          }
        }
    }
  }

  int chunks() const { return chunks_; }
  const std::vector<double>& buffer() const { return buffer_; }

 private:
  double* chunk_values(double* buffer, int fields, int c, int f) const {
    const std::size_t len = static_cast<std::size_t>(reach_[c] - lo_[c] + 1);
    return buffer + offset_[c] * static_cast<std::size_t>(fields) + static_cast<std::size_t>(f) * len;
  }

  std::int64_t builds_ = -1;
  Index n_ = -1;
  int chunks_ = 1;
  std::vector<Index> lo_, reach_;     ///< chunk rows [lo_[c], lo_[c + 1]); highest index written
  std::vector<std::size_t> offset_;   ///< start of chunk c's buffer, in values per field
  std::vector<int> sources_, source_list_;
  std::vector<double> buffer_;
};

}  // namespace relsph
