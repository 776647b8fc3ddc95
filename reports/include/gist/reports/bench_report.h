// The report of `gist bench`: the paper's tables with the paper's values
// beside ours, our extra tables and the figures, as Markdown, as one
// self-contained HTML page (figures embedded as base64 data URIs) and as one
// CSV per table. Input is the run's results.json (see harness bench) and the
// figure PNGs; this module reads no ground truth and knows nothing of the
// harness.
//
// A capability plugs its table in by adding a builder to BenchTables() that
// reads its section of results.json; sections still null are listed as
// pending, never filled with placeholder numbers.
//
//   GIST_ASSIGN_OR_RETURN(auto tables, BenchTables(results));
//   std::string md = BenchReportMarkdown(results, tables, figures);
//   GIST_ASSIGN_OR_RETURN(std::string html,
//                         BenchReportHtml(results, tables, figures));
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gist/common/status.h"

namespace gist::reports {

// One table of the report. Cells are display text; the first column of each
// row is its header (scope="row" in HTML).
struct ReportTable {
  std::string id;     // file stem of its CSV: "scenarios" → scenarios.csv
  std::string title;  // heading
  std::string note;   // a sentence under the table: sources, definitions
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
};

struct ReportFigure {
  std::string id;     // "occupancy"
  std::string title;  // caption
  std::string alt;    // what the image shows, for screen readers
  // The PNG. Markdown links it relative to the report (`relative`); HTML
  // embeds its bytes.
  std::filesystem::path png;
  std::string relative;  // "figures/occupancy.png"
};

// The paper's figures the report sets beside ours (GIST paper §4).
struct PaperFigures {
  int frames = 8668;    // frames of the store walk
  int keyframes = 660;  // after keyframe selection
  int mosaics = 39;     // mosaics sent to the VLM
};

// Every table results.json has the data for, in report order. Tables whose
// section is absent or null are left out (they appear under "pending").
// ParseError when results.json has an unexpected shape (a wrong type).
Result<std::vector<ReportTable>> BenchTables(const nlohmann::json& results);

// RFC 4180 CSV of the table (header row first).
std::string TableCsv(const ReportTable& table);
// A Markdown (GFM) table, numbers right-aligned; "—" where a cell is empty.
std::string TableMarkdown(const ReportTable& table);

std::string BenchReportMarkdown(const nlohmann::json& results,
                                const std::vector<ReportTable>& tables,
                                const std::vector<ReportFigure>& figures);

// Fails (IoError naming the file) when a figure cannot be read. Figures whose
// PNG does not exist are left out.
Result<std::string> BenchReportHtml(const nlohmann::json& results,
                                    const std::vector<ReportTable>& tables,
                                    const std::vector<ReportFigure>& figures);

// Base64 (RFC 4648, with padding).
std::string Base64(std::string_view bytes);

}  // namespace gist::reports
