// The elements of the report's page (report_html_elements.h).
#include "flapkit/report_html_elements.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "flapkit/common.h"
#include "sysid/file_io.h"
#include "sysid/text.h"

namespace flapkit {
namespace report_html_elements {
namespace {

namespace fs = std::filesystem;

// RFC 4648 base64, padded with '='.
std::string Base64(const std::string& in) {
  static const char* kTable = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (size_t i = 0; i < in.size(); i += 3) {
    const size_t n = std::min<size_t>(3, in.size() - i);  // bytes in this group of 3
    unsigned v = 0;
    for (size_t k = 0; k < 3; ++k) {
      v = (v << 8) | (k < n ? static_cast<unsigned char>(in[i + k]) : 0u);
    }
    for (size_t k = 0; k < 4; ++k) out += k <= n ? kTable[(v >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

constexpr const char* kStyle = R"(
body { font-family: "DejaVu Sans", "Liberation Sans", Arial, sans-serif; margin: 2em auto;
       max-width: 1000px; color: #222; background: #fff; line-height: 1.4; }
h1 { font-size: 1.6em; border-bottom: 2px solid #0072b2; padding-bottom: .2em; }
h2 { font-size: 1.25em; margin-top: 1.8em; color: #0072b2; }
table { border-collapse: collapse; margin: .6em 0 1em; font-size: .92em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: right; }
th { background: #eef4fa; }
td:first-child, th:first-child { text-align: left; }
figure { margin: 1em 0; }
figure img { width: 100%; border: 1px solid #ddd; }
figcaption { font-size: .85em; color: #555; }
.note { font-size: .85em; color: #555; }
.bad { color: #b00; font-weight: bold; }
)";

// Images loaded: the test (tests/apps/report_cli_test.cc) reads these attributes from the DOM
// that headless Chromium dumps after the load event.
constexpr const char* kScript = R"(
window.addEventListener('load', function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;
  document.body.setAttribute('data-images-total', imgs.length);
  document.body.setAttribute('data-images-loaded', ok);
});
)";

}  // namespace

std::string HtmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    const char* e = c == '&'   ? "&amp;"
                    : c == '<' ? "&lt;"
                    : c == '>' ? "&gt;"
                    : c == '"' ? "&quot;"
                               : nullptr;
    if (e != nullptr) {
      o += e;
    } else {
      o += c;
    }
  }
  return o;
}

std::string Text(const std::string& s) { return HtmlEscape(sysid::ValidUtf8(s)); }

std::string Num(double v, int digits) { return std::isfinite(v) ? Fmt(v, digits) : "&ndash;"; }
std::string Num(const std::optional<double>& v, int digits) {
  return v ? Num(*v, digits) : "&ndash;";
}
std::string YesNo(bool v) { return v ? "yes" : "no"; }

std::string Figure(const std::string& folder, const std::string& file, const std::string& caption) {
  const std::string bytes = sysid::ReadFile((fs::path(folder) / file).string());
  const std::string mime =
      file.size() > 4 && file.substr(file.size() - 4) == ".png" ? "image/png" : "image/svg+xml";
  return "<figure><img alt=\"" + HtmlEscape(caption) + "\" src=\"data:" + mime + ";base64," +
         Base64(bytes) + "\"><figcaption>" + HtmlEscape(caption) + " (<a href=\"" +
         HtmlEscape(file) + "\">" + HtmlEscape(file) + "</a>)</figcaption></figure>\n";
}

std::string Row(const std::vector<std::string>& cells, bool header) {
  std::string r = "<tr>";
  for (const std::string& c : cells)
    r += (header ? "<th>" : "<td>") + c + (header ? "</th>" : "</td>");
  return r + "</tr>\n";
}

std::string PageStart(const std::string& title) {
  return "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>" +
         HtmlEscape(title) + "</title>\n<style>" + kStyle + "</style>\n<script>" + kScript +
         "</script>\n</head>\n";
}

}  // namespace report_html_elements
}  // namespace flapkit
