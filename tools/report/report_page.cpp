#include "report_page.h"

#include <algorithm>
#include <cctype>

#include "report_assets.h"
#include "strata/error.h"

namespace strata::report {

std::string base64(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t{static_cast<unsigned char>(bytes[i])} << 16) |
                            (std::uint32_t{static_cast<unsigned char>(bytes[i + 1])} << 8) |
                            std::uint32_t{static_cast<unsigned char>(bytes[i + 2])};
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    std::uint32_t v = std::uint32_t{static_cast<unsigned char>(bytes[i])} << 16;
    if (rest == 2) v |= std::uint32_t{static_cast<unsigned char>(bytes[i + 1])} << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string dataUri(std::string_view mime, std::string_view bytes) {
  return "data:" + std::string(mime) + ";base64," + base64(bytes);
}

std::string escapeHtml(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string scriptSafeJson(const nlohmann::json& value) {
  // Invalid UTF-8 from a file (an error message, a name) becomes U+FFFD instead of an exception.
  const std::string text = value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

std::string renderPage(const nlohmann::json& model, const std::string& chart_js) {
  std::string lower(chart_js.size(), '\0');
  std::transform(chart_js.begin(), chart_js.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (lower.find("</script") != std::string::npos) {
    throw RuntimeError("the Chart.js file holds '</script', which cannot be inlined in a page");
  }
  const std::string title = model.value("title", std::string("strata report"));
  std::string page;
  page += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  page += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  page += "<meta name=\"generator\" content=\"strata report\">\n";
  page += "<title>" + escapeHtml(title) + " - strata report</title>\n";
  page += "<style>\n" + std::string(assets::kStyle) + "</style>\n";
  // The page's script first: it installs the error hooks before Chart.js runs.
  page += "<script>\n" + std::string(assets::kScript) + "</script>\n";
  page += "<script>\n" + chart_js + "\n</script>\n";
  page += "<script type=\"application/json\" id=\"report-data\">" + scriptSafeJson(model) +
          "</script>\n";
  page += "</head>\n<body>\n";
  page += "<noscript>This report is drawn by JavaScript; enable it to see the page.</noscript>\n";
  page += "<div id=\"report\"></div>\n";
  page += "<pre id=\"selftest\" hidden></pre>\n";
  page += "</body>\n</html>\n";
  return page;
}

}  // namespace strata::report
