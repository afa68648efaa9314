#pragma once
// Squared Euclidean distance between float vectors, the inner loop of descriptor matching
// (registration) and of VLAD's nearest-centre search (frontend): AVX2/FMA when the CPU has it,
// else four partial sums. The two paths sum in different orders, so their last bits differ; the
// choice is fixed per process (one CPU), which keeps runs on one host deterministic.
namespace jr {

float SquaredL2(const float* a, const float* b, int n);

}  // namespace jr
