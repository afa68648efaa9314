#pragma once
// Result rows of a batch (docs/batch.md): one JSON object per line in results.jsonl, the same rows
// as a flat table in results.csv. Rows are appended whole (one write, then fsync), and the CSV is
// regenerated atomically, so a batch killed at any moment leaves no partial row.
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "io/json.h"

namespace jr::batch {

struct ResultRow {
  std::string id;        // deterministic run id (sequence checksum + config + seed)
  int index = 0;         // position in the batch plan (rows are sorted by it)
  std::string sequence;  // the manifest's sequence name
  std::string sequence_checksum;
  Json overrides = Json::object();  // the grid point: dotted key -> value
  std::optional<int64_t> seed;
  int repeat = 0;
  std::string status;      // "ok" or "failed"
  std::string reason;      // why it failed (empty when ok)
  double wall_time_s = 0;  // s, run + eval
  double run_time_s = 0, eval_time_s = 0;
  std::string metrics_hash;       // hash of RUN/metrics.json, verified on --resume
  Json metrics = Json::object();  // flattened metrics.json: "camera.ate_rmse_m" -> value

  bool Ok() const { return status == "ok"; }
  Json ToJson() const;
  static ResultRow FromJson(const Json& j, const std::string& where);
  // The pairing key of compare: sequence, overrides and seed (not the repeat).
  std::string PairKey() const;
};

// Flattens nested objects and arrays of objects into dotted keys ("objects.0.f1"); arrays of
// scalars (e.g. an alignment matrix), "warnings" and the provenance fields ("run", "sequence",
// "side_files", "format": paths that differ between identical runs) are left out.
Json FlattenMetrics(const Json& metrics);

// Reads results.jsonl. A torn last line (a batch killed mid-write on a crashed machine) is
// dropped with a warning; any other bad line is an error naming the file and line.
std::vector<ResultRow> ReadResultsJsonl(const std::filesystem::path& path);
// Reads a batch folder (DIR/results.jsonl) or a results.jsonl file.
std::vector<ResultRow> ReadResults(const std::filesystem::path& dir_or_file);

// results.csv: id,index,sequence,overrides,seed,repeat,status,reason,wall_time_s,run_time_s,
// eval_time_s,<every metric, sorted>; RFC 4180 quoting.
std::string FormatResultsCsv(const std::vector<ResultRow>& rows);

// Writes results.jsonl and results.csv atomically from rows (sorted by index).
void WriteResultFiles(const std::filesystem::path& dir, std::vector<ResultRow> rows);

// Appends rows to DIR/results.jsonl (one write + fsync per row) and keeps DIR/results.csv in
// step; safe to call from several threads.
class ResultSink {
 public:
  ResultSink(std::filesystem::path dir, std::vector<ResultRow> existing);
  ~ResultSink();
  ResultSink(const ResultSink&) = delete;
  ResultSink& operator=(const ResultSink&) = delete;
  void Append(const ResultRow& row);
  // Rewrites both files sorted by plan index (the final, deterministic order).
  void Finish();
  std::vector<ResultRow> rows() const;

 private:
  std::filesystem::path dir_;
  mutable std::mutex mutex_;
  std::vector<ResultRow> rows_;
  int fd_ = -1;
};

}  // namespace jr::batch
