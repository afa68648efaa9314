#include "frontend/vlad.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <sstream>

#include "core/distance.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/rng.h"

namespace jr {
namespace {

void L2Normalise(float* v, size_t n) {
  double s = 0.0;
  for (size_t i = 0; i < n; ++i) s += static_cast<double>(v[i]) * v[i];
  if (s <= 0.0) return;
  const float inv = static_cast<float>(1.0 / std::sqrt(s));
  for (size_t i = 0; i < n; ++i) v[i] *= inv;
}

}  // namespace

void KMeansOptions::Check() const {
  JR_CHECK(k >= 1, "kmeans.k must be >= 1, got ", k);
  JR_CHECK(max_iterations >= 1, "kmeans.max_iterations must be >= 1, got ", max_iterations);
  JR_CHECK(max_samples >= k, "kmeans.max_samples must be >= k, got ", max_samples);
  JR_CHECK(tolerance >= 0.0, "kmeans.tolerance must be >= 0, got ", tolerance);
}

int DescriptorDimOf(const std::string& descriptor) {
  if (descriptor == "sift" || descriptor == "rootsift") return 128;
  if (descriptor == "orb") return 256;
  return 0;
}

Vocabulary TrainVocabulary(const cv::Mat& descriptors, const KMeansOptions& options,
                           const std::string& descriptor_type, const std::string& source) {
  options.Check();
  const int want_dim = DescriptorDimOf(descriptor_type);
  JR_CHECK(want_dim > 0, "vocabulary descriptor type must be sift, rootsift or orb, got '",
           descriptor_type, "'");
  JR_CHECK(descriptors.type() == CV_32F, "TrainVocabulary: descriptors must be CV_32F");
  JR_CHECK(descriptors.cols == want_dim, "TrainVocabulary: ", descriptor_type, " descriptors have ",
           want_dim, " columns, got ", descriptors.cols);
  JR_CHECK(descriptors.rows >= options.k, "TrainVocabulary: ", descriptors.rows,
           " descriptors are too few for k = ", options.k);
  Rng rng(options.seed);
  const int dim = descriptors.cols;
  // Seeded subsample (partial Fisher-Yates).
  std::vector<int> idx(static_cast<size_t>(descriptors.rows));
  std::iota(idx.begin(), idx.end(), 0);
  const int n = std::min(descriptors.rows, options.max_samples);
  for (int i = 0; i < n; ++i) {
    const int j = i + static_cast<int>(rng.UniformInt(static_cast<uint64_t>(descriptors.rows - i)));
    std::swap(idx[static_cast<size_t>(i)], idx[static_cast<size_t>(j)]);
  }
  cv::Mat data(n, dim, CV_32F);
  for (int i = 0; i < n; ++i) descriptors.row(idx[static_cast<size_t>(i)]).copyTo(data.row(i));

  // k-means++ seeding (Arthur & Vassilvitskii 2007).
  const int k = options.k;
  cv::Mat centres(k, dim, CV_32F);
  std::vector<double> d2(static_cast<size_t>(n), std::numeric_limits<double>::infinity());
  int pick = static_cast<int>(rng.UniformInt(static_cast<uint64_t>(n)));
  for (int c = 0; c < k; ++c) {
    data.row(pick).copyTo(centres.row(c));
    double total = 0.0;
    for (int i = 0; i < n; ++i) {
      const double d = SquaredL2(data.ptr<float>(i), centres.ptr<float>(c), dim);
      d2[static_cast<size_t>(i)] = std::min(d2[static_cast<size_t>(i)], d);
      total += d2[static_cast<size_t>(i)];
    }
    if (c + 1 == k) break;
    if (total <= 0.0) {  // fewer distinct descriptors than k: repeat points, stay deterministic
      pick = static_cast<int>(rng.UniformInt(static_cast<uint64_t>(n)));
      continue;
    }
    double r = rng.Uniform() * total;
    pick = n - 1;
    for (int i = 0; i < n; ++i) {
      r -= d2[static_cast<size_t>(i)];
      if (r <= 0.0) {
        pick = i;
        break;
      }
    }
  }

  // Lloyd iterations.
  Vocabulary vocab;
  vocab.descriptor = descriptor_type;
  vocab.seed = options.seed;
  vocab.source = source;
  vocab.centres = centres;
  std::vector<int> assign(static_cast<size_t>(n), 0);
  std::vector<float> dist(static_cast<size_t>(n), 0.f);
  std::vector<double> sums(static_cast<size_t>(k) * dim);
  std::vector<int> counts(static_cast<size_t>(k));
  for (int it = 0; it < options.max_iterations; ++it) {
    for (int i = 0; i < n; ++i) {
      assign[static_cast<size_t>(i)] = NearestCentre(vocab, data.ptr<float>(i));
      dist[static_cast<size_t>(i)] = SquaredL2(
          data.ptr<float>(i), vocab.centres.ptr<float>(assign[static_cast<size_t>(i)]), dim);
    }
    std::fill(sums.begin(), sums.end(), 0.0);
    std::fill(counts.begin(), counts.end(), 0);
    for (int i = 0; i < n; ++i) {
      const int c = assign[static_cast<size_t>(i)];
      ++counts[static_cast<size_t>(c)];
      const float* x = data.ptr<float>(i);
      double* s = &sums[static_cast<size_t>(c) * dim];
      for (int j = 0; j < dim; ++j) s[j] += x[j];
    }
    double max_shift = 0.0;
    for (int c = 0; c < k; ++c) {
      float* centre = vocab.centres.ptr<float>(c);
      std::vector<float> next(static_cast<size_t>(dim));
      if (counts[static_cast<size_t>(c)] == 0) {
        // Empty cluster: move it to the point worst served by its centre.
        const int far = static_cast<int>(std::max_element(dist.begin(), dist.end()) - dist.begin());
        std::copy(data.ptr<float>(far), data.ptr<float>(far) + dim, next.begin());
        dist[static_cast<size_t>(far)] = 0.f;
      } else {
        for (int j = 0; j < dim; ++j) {
          next[static_cast<size_t>(j)] = static_cast<float>(sums[static_cast<size_t>(c) * dim + j] /
                                                            counts[static_cast<size_t>(c)]);
        }
      }
      max_shift =
          std::max(max_shift, std::sqrt(static_cast<double>(SquaredL2(centre, next.data(), dim))));
      std::copy(next.begin(), next.end(), centre);
    }
    if (max_shift <= options.tolerance) break;
  }
  return vocab;
}

int NearestCentre(const Vocabulary& vocab, const float* descriptor) {
  int best = 0;
  float best_d = std::numeric_limits<float>::infinity();
  for (int c = 0; c < vocab.k(); ++c) {
    const float d = SquaredL2(descriptor, vocab.centres.ptr<float>(c), vocab.dim());
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  return best;
}

std::vector<float> ComputeVlad(const Vocabulary& vocab, const cv::Mat& descriptors,
                               const std::vector<int>* rows, const VladOptions& options) {
  options.Check();
  JR_CHECK(vocab.k() > 0, "ComputeVlad: empty vocabulary");
  const int count = rows ? static_cast<int>(rows->size()) : descriptors.rows;
  if (count == 0 || descriptors.empty()) return {};
  JR_CHECK(descriptors.type() == CV_32F && descriptors.cols == vocab.dim(),
           "ComputeVlad: descriptors must be CV_32F with ", vocab.dim(), " columns (got type ",
           descriptors.type(), ", ", descriptors.cols, " columns)");
  const int dim = vocab.dim();
  std::vector<float> v(static_cast<size_t>(vocab.k()) * dim, 0.f);
  for (int r = 0; r < count; ++r) {
    const int row = rows ? (*rows)[static_cast<size_t>(r)] : r;
    JR_CHECK(row >= 0 && row < descriptors.rows, "ComputeVlad: row ", row, " out of range");
    const float* x = descriptors.ptr<float>(row);
    const int c = NearestCentre(vocab, x);
    const float* centre = vocab.centres.ptr<float>(c);
    float* block = &v[static_cast<size_t>(c) * dim];
    for (int j = 0; j < dim; ++j) block[j] += x[j] - centre[j];
  }
  if (options.power_normalise) {
    for (float& x : v) x = std::copysign(std::sqrt(std::fabs(x)), x);
  }
  if (options.intra_normalise) {
    for (int c = 0; c < vocab.k(); ++c)
      L2Normalise(&v[static_cast<size_t>(c) * dim], static_cast<size_t>(dim));
  }
  double norm2 = 0.0;
  for (const float x : v) norm2 += static_cast<double>(x) * x;
  if (norm2 <= 0.0) return {};
  L2Normalise(v.data(), v.size());
  return v;
}

float VladSimilarity(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.empty() || a.size() != b.size()) return 0.f;
  double s = 0.0;
  for (size_t i = 0; i < a.size(); ++i) s += static_cast<double>(a[i]) * b[i];
  return static_cast<float>(s);
}

std::vector<std::pair<int, float>> RetrieveTopK(const std::vector<float>& query,
                                                const std::vector<std::vector<float>>& database,
                                                int k) {
  std::vector<std::pair<int, float>> scored;
  if (query.empty() || k <= 0) return scored;
  for (size_t i = 0; i < database.size(); ++i) {
    if (database[i].size() != query.size()) continue;
    scored.emplace_back(static_cast<int>(i), VladSimilarity(query, database[i]));
  }
  const size_t keep = std::min(scored.size(), static_cast<size_t>(k));
  std::partial_sort(scored.begin(), scored.begin() + static_cast<long>(keep), scored.end(),
                    [](const auto& a, const auto& b) {
                      return a.second != b.second ? a.second > b.second : a.first < b.first;
                    });
  scored.resize(keep);
  return scored;
}

std::string VocabularyToText(const Vocabulary& vocab) {
  JR_CHECK(vocab.source.find('\n') == std::string::npos, "vocabulary source must be one line");
  std::ostringstream os;
  os << kVocabFormat << ' ' << kVocabVersion << '\n'
     << "descriptor " << vocab.descriptor << '\n'
     << "k " << vocab.k() << '\n'
     << "dim " << vocab.dim() << '\n'
     << "seed " << vocab.seed << '\n'
     << "source " << vocab.source << '\n'
     << "centres\n";
  char buf[32];
  for (int c = 0; c < vocab.k(); ++c) {
    const float* row = vocab.centres.ptr<float>(c);
    for (int j = 0; j < vocab.dim(); ++j) {
      std::snprintf(buf, sizeof(buf), "%.9g", static_cast<double>(row[j]));
      os << (j ? " " : "") << buf;
    }
    os << '\n';
  }
  return os.str();
}

void SaveVocabulary(const Vocabulary& vocab, const std::filesystem::path& path) {
  WriteFileAtomic(path, VocabularyToText(vocab));
}

Vocabulary ParseVocabulary(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  auto next = [&](const std::string& key) {
    JR_CHECK(std::getline(in, line), source, ": line ", line_no + 1, ": expected '", key,
             "', got end of file");
    ++line_no;
    JR_CHECK(line.rfind(key + " ", 0) == 0 || line == key, source, ": line ", line_no,
             ": expected '", key, "', got '", line.substr(0, 40), "'");
    return line.size() > key.size() ? line.substr(key.size() + 1) : std::string();
  };
  auto to_int = [&](const std::string& s, const char* field) {
    size_t pos = 0;
    long long v = 0;
    try {
      v = std::stoll(s, &pos);
    } catch (const std::exception&) {
      pos = 0;
    }
    JR_CHECK(pos == s.size() && pos > 0, source, ": line ", line_no, ": field ", field,
             " is not an integer: '", s, "'");
    return v;
  };
  const std::string version = next(kVocabFormat);
  JR_CHECK(to_int(version, "version") == kVocabVersion, source, ": line 1: unsupported version ",
           version, " (this build reads version ", kVocabVersion, ")");
  Vocabulary vocab;
  vocab.descriptor = next("descriptor");
  const int want_dim = DescriptorDimOf(vocab.descriptor);
  JR_CHECK(want_dim > 0, source, ": line ", line_no,
           ": descriptor must be sift, rootsift or orb, got '", vocab.descriptor, "'");
  const long long k = to_int(next("k"), "k");
  JR_CHECK(k >= 1 && k <= 1 << 16, source, ": line ", line_no, ": k out of range: ", k);
  const long long dim = to_int(next("dim"), "dim");
  JR_CHECK(dim == want_dim, source, ": line ", line_no, ": dim ", dim, " does not fit descriptor ",
           vocab.descriptor, " (", want_dim, ")");
  vocab.seed = static_cast<uint64_t>(to_int(next("seed"), "seed"));
  vocab.source = next("source");
  next("centres");
  vocab.centres = cv::Mat(static_cast<int>(k), static_cast<int>(dim), CV_32F);
  for (int c = 0; c < k; ++c) {
    JR_CHECK(std::getline(in, line), source, ": line ", line_no + 1, ": expected centre ", c,
             " of ", k, ", got end of file");
    ++line_no;
    const char* p = line.c_str();
    float* row = vocab.centres.ptr<float>(c);
    for (int j = 0; j < dim; ++j) {
      char* end = nullptr;
      const float x = std::strtof(p, &end);
      JR_CHECK(end != p && std::isfinite(x), source, ": line ", line_no, ": centre ", c,
               " has a bad or missing value at column ", j + 1);
      row[j] = x;
      p = end;
    }
    while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
    JR_CHECK(*p == '\0', source, ": line ", line_no, ": centre ", c, " has more than ", dim,
             " values");
  }
  while (std::getline(in, line)) {
    ++line_no;
    JR_CHECK(line.find_first_not_of(" \t\r") == std::string::npos, source, ": line ", line_no,
             ": unexpected content after the last centre");
  }
  return vocab;
}

Vocabulary LoadVocabulary(const std::filesystem::path& path) {
  return ParseVocabulary(ReadFileToString(path), path.string());
}

}  // namespace jr
