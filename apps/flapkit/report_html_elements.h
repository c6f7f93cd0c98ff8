// The elements of the report's page (report_html_elements.cc), for report_html.cc: escaped text,
// table cells and rows, figures embedded as data: URIs, and the page's head with its style.
#ifndef FLAPKIT_REPORT_HTML_ELEMENTS_H_
#define FLAPKIT_REPORT_HTML_ELEMENTS_H_

#include <optional>
#include <string>
#include <vector>

namespace flapkit {
namespace report_html_elements {

/// `s` with & < > " escaped.
std::string HtmlEscape(const std::string& s);

/// A text for a table cell. The bytes that are not UTF-8 are shown as \xNN, as the stages'
/// --json showed them when the report read them back (sysid/text.h).
std::string Text(const std::string& s);

/// A number for a table cell: %.*g, "&ndash;" when absent or not finite (null in --json).
std::string Num(double v, int digits = 4);
std::string Num(const std::optional<double>& v, int digits);

/// "yes" or "no".
std::string YesNo(bool v);

/// One table row; `header`: of <th> cells.
std::string Row(const std::vector<std::string>& cells, bool header = false);

/// The figure `file` of `folder`, embedded (base64), with its caption and a link to the file
/// beside the page.
std::string Figure(const std::string& folder, const std::string& file, const std::string& caption);

/// The page up to its body: the doctype, `title` (escaped), the style and the script that
/// counts the images loaded.
std::string PageStart(const std::string& title);

}  // namespace report_html_elements
}  // namespace flapkit

#endif  // FLAPKIT_REPORT_HTML_ELEMENTS_H_
