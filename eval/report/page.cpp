#include "eval/report/page.h"

#include "eval/report/common.h"

namespace jr::report {

namespace {

const char* kStyle = R"(body{font-family:sans-serif;margin:1.5em;color:#222;background:#fff}
h1{font-size:1.5em}h2{border-bottom:1px solid #ccc;margin-top:1.6em}
figure{display:inline-block;margin:0 .6em .8em 0;vertical-align:top}
figure img{display:block;max-width:100%;border:1px solid #ddd}
figcaption{font-size:.8em;color:#555;max-width:480px}
table{border-collapse:collapse;margin:.5em 0;font-size:.9em}
th,td{border:1px solid #ccc;padding:.2em .5em;text-align:right}
th{background:#f0f0f0}table.kv th{text-align:left}
th.sortable{cursor:pointer}th.sortable:after{content:" \2195";color:#999}
td.better{background:#c8f0c8}td.worse{background:#f6c6c6}td.txt{text-align:left}
.missing{color:#a04000}.swatch{display:inline-block;width:.9em;height:.9em;margin-right:.4em;vertical-align:middle}
)";

}  // namespace

std::string Page::Html() const {
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      // Nothing but the report's own files may load; the page must work offline.
      "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src 'self' "
      "file: data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n"
      "<title>" +
      HtmlEscape(title_) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n<h1>" +
      HtmlEscape(title_) + "</h1>\n" + body_;
  if (!script_.empty()) h += "<script>\n" + script_ + "</script>\n";
  h += "</body>\n</html>\n";
  return h;
}

std::string MissingSection(const std::vector<std::string>& missing,
                           const std::vector<std::string>& warnings) {
  std::string h;
  if (!missing.empty()) {
    h += "<h2 id=\"missing\">Missing</h2>\n<ul class=\"missing\">\n";
    for (const auto& m : missing) h += "<li>" + HtmlEscape(m) + "</li>\n";
    h += "</ul>\n";
  }
  if (!warnings.empty()) {
    h += "<details><summary>" + std::to_string(warnings.size()) + " warnings</summary><ul>\n";
    for (const auto& w : warnings) h += "<li>" + HtmlEscape(w) + "</li>\n";
    h += "</ul></details>\n";
  }
  return h;
}

}  // namespace jr::report
