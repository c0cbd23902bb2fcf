// Unit tests of the symmetric pair pass (include/relsph/pair_loop.hpp): the chunked sums equal a
// brute-force pair sum to round-off, are the same bits for every thread count, and the chunk
// plan follows the particle order (spatially ordered: many short chunks; random: fewer).
#include "relsph/pair_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <random>
#include <string>
#include <vector>

using relsph::Index;
using relsph::PairLoop;

namespace {

int failures = 0;

void check(bool ok, const std::string& what) {
  std::printf("%s: %s\n", ok ? "ok" : "FAILED", what.c_str());
  if (!ok) ++failures;
}

/// A half list (b > a) of points on a line, neighbours within `reach` places; `shuffle` permutes
/// the particle numbers (a random order: every row's neighbours spread over the whole set).
struct HalfList {
  std::vector<Index> offsets;
  std::vector<std::int32_t> indices;
  std::vector<double> value;
};

HalfList make_list(Index n, int reach, bool shuffle, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::vector<Index> label(n);
  std::iota(label.begin(), label.end(), Index(0));
  if (shuffle) std::shuffle(label.begin(), label.end(), rng);
  std::vector<std::vector<std::int32_t>> rows(n);
  for (Index p = 0; p < n; ++p)
    for (int d = 1; d <= reach && p + d < n; ++d) {
      const Index a = std::min(label[p], label[p + d]), b = std::max(label[p], label[p + d]);
      rows[a].push_back(static_cast<std::int32_t>(b));
    }
  HalfList h;
  h.offsets.assign(n + 1, 0);
  for (Index a = 0; a < n; ++a) {
    h.offsets[a + 1] = h.offsets[a] + static_cast<Index>(rows[a].size());
    h.indices.insert(h.indices.end(), rows[a].begin(), rows[a].end());
  }
  std::uniform_real_distribution<double> u(0.5, 1.5);
  h.value.resize(n);
  for (auto& v : h.value) v = u(rng);
  return h;
}

/// Two fields: sum_b v_a v_b (symmetric) and sum_b (v_b - v_a) (antisymmetric), as a pass body.
std::vector<double> run_pass(PairLoop& loop, const HalfList& h, int threads) {
  const Index n = static_cast<Index>(h.value.size());
  omp_set_num_threads(threads);
  std::vector<double> out(2 * n, -1.0);
  double* fields[2] = {out.data(), out.data() + n};
  loop.plan(n, h.offsets, h.indices, 1);
  loop.run(n, 2, fields, [&](Index lo, Index hi, const relsph::PairSums* acc) {
    for (Index a = lo; a < hi; ++a)
      for (Index p = h.offsets[a]; p < h.offsets[a + 1]; ++p) {
        const Index b = h.indices[p];
        const double prod = h.value[a] * h.value[b], diff = h.value[b] - h.value[a];
        acc[0][a] += prod, acc[0][b] += prod;
        acc[1][a] += diff, acc[1][b] -= diff;
      }
  });
  return out;
}

std::vector<double> brute_force(const HalfList& h) {
  const Index n = static_cast<Index>(h.value.size());
  std::vector<double> out(2 * n, 0.0);
  for (Index a = 0; a < n; ++a)
    for (Index p = h.offsets[a]; p < h.offsets[a + 1]; ++p) {
      const Index b = h.indices[p];
      out[a] += h.value[a] * h.value[b], out[b] += h.value[a] * h.value[b];
      out[n + a] += h.value[b] - h.value[a], out[n + b] += h.value[a] - h.value[b];
    }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s SCRATCH_DIR\n", argv[0]);
    return 2;
  }
  for (const bool shuffle : {false, true}) {
    const std::string order = shuffle ? "random order" : "spatial order";
    const HalfList h = make_list(20000, 12, shuffle, shuffle ? 7u : 3u);
    PairLoop loop;
    const std::vector<double> one = run_pass(loop, h, 1);
    const int chunks = loop.chunks();
    const std::vector<double> exact = brute_force(h);
    double worst = 0.0, antisymmetric = 0.0;
    for (std::size_t i = 0; i < exact.size(); ++i) worst = std::max(worst, std::abs(one[i] - exact[i]) / std::max(1.0, std::abs(exact[i])));
    for (Index a = 0; a < 20000; ++a) antisymmetric += one[20000 + a];
    check(worst < 1e-13, order + ": chunked sums = brute-force pair sums (" + std::to_string(worst) + ")");
    check(std::abs(antisymmetric) < 1e-9, order + ": antisymmetric pair terms sum to zero");
    for (int threads : {2, 3, 4, 7}) {
      PairLoop other;
      const std::vector<double> t = run_pass(other, h, threads);
      check(other.chunks() == chunks && std::memcmp(t.data(), one.data(), one.size() * sizeof(double)) == 0,
            order + ": " + std::to_string(threads) + " threads give the bits of 1 thread");
    }
    // the plan keeps the buffers within the budget
    check(static_cast<double>(loop.buffer().size()) <= PairLoop::kBufferBudget * 20000 * 2 + 1,
          order + ": buffers within the budget (" + std::to_string(loop.buffer().size()) + " values)");
    if (!shuffle)
      check(chunks == PairLoop::kMaxChunks, "spatial order: the most chunks (" + std::to_string(chunks) + ")");
    else
      check(chunks < PairLoop::kMaxChunks && chunks >= 1, "random order: fewer chunks (" + std::to_string(chunks) + ")");
  }
  {
    // A small set runs in one sweep straight into the outputs: the same as the brute force, bit for bit.
    const HalfList h = make_list(1000, 8, false, 5u);
    PairLoop loop;
    const std::vector<double> one = run_pass(loop, h, 2);
    check(one == brute_force(h), "below kParallelMin: one sweep, the brute-force order");
  }
  std::printf("%s: %d failure(s)\n", failures ? "FAILED" : "OK", failures);
  return failures;
}
