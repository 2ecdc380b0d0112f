// The HTML of a `strata report` page: one self-contained file that works offline. It holds, in
// this order, the style sheet (report.css), the page's script (report.js, which hooks
// window.onerror and console.error before anything else runs), Chart.js, and the model
// (report_data.h) as one JSON blob in <script type="application/json" id="report-data">.
// Images are base64 data URIs inside the blob; nothing is fetched.
//
// Contract
// - scriptSafeJson() is the JSON text with every '<' written as \u003c. JSON has '<' only
//   inside strings, so the text parses to the same value, and no "</script" or "<!--" in a
//   string can end or confuse the element that holds it.
// - renderPage() refuses (strata::RuntimeError) a Chart.js text that holds "</script", which
//   would end its element early.
// - escapeHtml() escapes & < > " ' for text and attribute values.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace strata::report {

std::string base64(std::string_view bytes);

// "data:MIME;base64,..."
std::string dataUri(std::string_view mime, std::string_view bytes);

std::string escapeHtml(std::string_view text);

std::string scriptSafeJson(const nlohmann::json& value);

std::string renderPage(const nlohmann::json& model, const std::string& chart_js);

}  // namespace strata::report
