#include "stereo_sequence.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "strata/error.h"
#include "strata/formats/image_header.h"
#include "strata/formats/time_text.h"

namespace strata::drivers {
namespace {

namespace fs = std::filesystem;

constexpr int kDigits = 6;

std::string frameName(std::size_t frame, const char* side) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06zu_%s.png", frame, side);
  return buf;
}

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

// What the IHDR chunk of a PNG says. Reading 26 bytes per image lets the constructor check
// sizes of a whole sequence without decoding it.
struct PngHeader {
  std::uint32_t width = 0, height = 0;
  int bit_depth = 0;
  int color_type = 0;
};

PngHeader readPngHeader(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError("cannot open image '" + file.string() + "'");
  std::array<unsigned char, 26> b{};
  in.read(reinterpret_cast<char*>(b.data()), b.size());
  static constexpr std::array<unsigned char, 8> kSignature = {0x89, 'P',  'N',  'G',
                                                              '\r', '\n', 0x1a, '\n'};
  if (in.gcount() != static_cast<std::streamsize>(b.size()) ||
      !std::equal(kSignature.begin(), kSignature.end(), b.begin()) ||
      std::string(reinterpret_cast<const char*>(b.data() + 12), 4) != "IHDR") {
    throw InputError("image '" + file.string() + "' is not a PNG file (corrupt or wrong format)");
  }
  auto be32 = [&](std::size_t at) {
    return (std::uint32_t(b[at]) << 24) | (std::uint32_t(b[at + 1]) << 16) |
           (std::uint32_t(b[at + 2]) << 8) | std::uint32_t(b[at + 3]);
  };
  PngHeader h;
  h.width = be32(16);
  h.height = be32(20);
  h.bit_depth = b[24];
  h.color_type = b[25];
  if (h.width == 0 || h.height == 0) {
    throw InputError("image '" + file.string() + "' has a zero size in its PNG header (corrupt)");
  }
  // Before anything decodes it: the decoder allocates what the header claims.
  formats::checkImageSize({h.width, h.height, "PNG"}, "image '" + file.string() + "'");
  if (h.bit_depth > 8) {
    throw InputError("image '" + file.string() + "' is " + std::to_string(h.bit_depth) +
                     "-bit; stereo sequence images must be 8-bit grey or colour");
  }
  return h;
}

std::string sizeText(std::uint32_t w, std::uint32_t h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

// Reads one image as 8-bit grey or BGR. imread reports failures by returning an empty Mat
// (and may throw cv::Exception for some broken files); both become an InputError.
cv::Mat decode(const fs::path& file, bool color) {
  cv::Mat raw;
  try {
    raw = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError("cannot decode image '" + file.string() + "': " + e.what());
  }
  if (raw.empty()) {
    throw InputError("cannot decode image '" + file.string() + "' (unreadable or corrupt)");
  }
  if (raw.depth() != CV_8U) {
    throw InputError("image '" + file.string() + "' is not 8-bit after decoding");
  }
  cv::Mat out;
  const int ch = raw.channels();
  if (color) {
    if (ch == 3) {
      out = raw;
    } else if (ch == 1) {
      cv::cvtColor(raw, out, cv::COLOR_GRAY2BGR);
    } else if (ch == 4) {
      cv::cvtColor(raw, out, cv::COLOR_BGRA2BGR);
    }
  } else {
    if (ch == 1) {
      out = raw;
    } else if (ch == 3) {
      cv::cvtColor(raw, out, cv::COLOR_BGR2GRAY);
    } else if (ch == 4) {
      cv::cvtColor(raw, out, cv::COLOR_BGRA2GRAY);
    }
  }
  if (out.empty()) {
    throw InputError("image '" + file.string() + "' has " + std::to_string(ch) +
                     " channels; expected grey or colour");
  }
  return out;
}

}  // namespace

StereoSequence::StereoSequence(const fs::path& folder) : folder_(folder) {
  std::error_code ec;
  if (!fs::is_directory(folder_, ec)) {
    throw InputError("stereo sequence folder '" + folder_.string() + "' " +
                     (fs::exists(folder_, ec) ? "is not a folder" : "does not exist"));
  }
  const fs::path times = timesPath();
  std::ifstream in(times);
  if (!in) {
    throw InputError("stereo sequence folder '" + folder_.string() +
                     "' has no times.txt (one stamp in seconds per frame, line 1 = frame 0)");
  }

  // times.txt: line n (1-based) holds frame n - 1's stamp.
  std::string line;
  std::size_t line_no = 0;
  std::size_t first_blank = 0;  // line number of a blank line not yet followed by a stamp
  while (std::getline(in, line)) {
    ++line_no;
    const std::string text = trim(line);
    if (text.empty()) {
      if (first_blank == 0) first_blank = line_no;
      continue;
    }
    const std::string where = times.string() + ":" + std::to_string(line_no) + ": ";
    if (first_blank != 0) {
      throw InputError(times.string() + ":" + std::to_string(first_blank) +
                       ": blank line before the last stamp (line n must hold frame n-1's stamp)");
    }
    if (text.find_first_of(" \t") != std::string::npos) {
      throw InputError(where + "expected one stamp in seconds, got '" + text + "'");
    }
    const std::optional<Time> t = formats::parseDecimalSeconds(text);
    if (!t) throw InputError(where + "'" + text + "' is not a stamp in seconds");
    if (!stamps_.empty() && *t < stamps_.back()) {
      throw InputError(where + "time goes backwards: " + formats::formatDecimalSeconds(*t) +
                       " s after " + formats::formatDecimalSeconds(stamps_.back()) +
                       " s on the line before");
    }
    stamps_.push_back(*t);
  }
  if (in.bad()) throw InputError("cannot read '" + times.string() + "'");

  // Index the images: which frame numbers have which side.
  // Sorted, so that of several bad files the same one is named on every run.
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder_, ec)) files.push_back(entry.path());
  if (ec) throw InputError("cannot list '" + folder_.string() + "': " + ec.message());
  std::sort(files.begin(), files.end());
  std::map<std::size_t, std::array<bool, 2>> found;
  for (const fs::path& file : files) {
    const std::string name = file.filename().string();
    int side = -1;
    std::string prefix;
    for (int s = 0; s < 2; ++s) {
      const std::string suffix = s == 0 ? "_left.png" : "_right.png";
      if (name.size() > suffix.size() &&
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
        side = s;
        prefix = name.substr(0, name.size() - suffix.size());
      }
    }
    if (side < 0) continue;
    const bool digits =
        prefix.size() == kDigits && std::all_of(prefix.begin(), prefix.end(), [](char c) {
          return std::isdigit(static_cast<unsigned char>(c));
        });
    if (!digits) {
      throw InputError("image '" + file.string() +
                       "' is not named NNNNNN_left.png / NNNNNN_right.png (six-digit frame "
                       "number)");
    }
    const std::size_t frame = std::stoul(prefix);
    if (frame >= stamps_.size()) {
      throw InputError(
          "image '" + file.string() + "' has no stamp: '" + times.string() + "' lists " +
          std::to_string(stamps_.size()) + " frames (0.." +
          (stamps_.empty() ? std::string("none") : std::to_string(stamps_.size() - 1)) + ")");
    }
    found[frame][side] = true;
  }

  for (std::size_t i = 0; i < stamps_.size(); ++i) {
    const auto it = found.find(i);
    for (int s = 0; s < 2; ++s) {
      if (it == found.end() || !it->second[s]) {
        throw InputError("frame " + std::to_string(i) + " is missing its image '" +
                         (s == 0 ? leftPath(i) : rightPath(i)).string() + "' (" + times.string() +
                         ":" + std::to_string(i + 1) + " has its stamp)");
      }
    }
    const PngHeader l = readPngHeader(leftPath(i));
    const PngHeader r = readPngHeader(rightPath(i));
    if (l.width != r.width || l.height != r.height) {
      throw InputError("image '" + rightPath(i).string() + "' is " + sizeText(r.width, r.height) +
                       " but its left image '" + leftPath(i).string() + "' is " +
                       sizeText(l.width, l.height));
    }
    if (i == 0) {
      width_ = l.width;
      height_ = l.height;
    } else if (l.width != width_ || l.height != height_) {
      throw InputError("image '" + leftPath(i).string() + "' is " + sizeText(l.width, l.height) +
                       " but frame 0 ('" + leftPath(0).string() + "') is " +
                       sizeText(width_, height_));
    }
  }
}

fs::path StereoSequence::leftPath(std::size_t frame) const {
  return folder_ / frameName(frame, "left");
}
fs::path StereoSequence::rightPath(std::size_t frame) const {
  return folder_ / frameName(frame, "right");
}

void StereoSequence::checkSize(const formats::Calibration& c) const {
  if (size() == 0) return;
  if (width_ != c.stereo.left.width || height_ != c.stereo.left.height) {
    throw InputError("image '" + leftPath(0).string() + "' is " + sizeText(width_, height_) +
                     " but '" + c.path.string() + "' gives camera width x height " +
                     sizeText(c.stereo.left.width, c.stereo.left.height));
  }
}

void StereoSequence::read(std::size_t frame, bool color, cv::Mat& left, cv::Mat& right) const {
  left = decode(leftPath(frame), color);
  right = decode(rightPath(frame), color);
  // The headers were checked at indexing; a file replaced since then is caught here.
  for (const auto& [mat, path] : {std::pair{&left, leftPath(frame)}, {&right, rightPath(frame)}}) {
    if (static_cast<std::uint32_t>(mat->cols) != width_ ||
        static_cast<std::uint32_t>(mat->rows) != height_) {
      throw InputError("image '" + path.string() + "' decodes to " +
                       sizeText(mat->cols, mat->rows) + ", not the sequence's " +
                       sizeText(width_, height_));
    }
  }
}

fs::path findCalibration(const fs::path& folder, const fs::path& given) {
  std::error_code ec;
  if (!given.empty()) {
    if (!fs::exists(given, ec)) {
      throw InputError("calibration file '" + given.string() + "' does not exist");
    }
    return given;
  }
  const fs::path here = folder / "calibration.yaml";
  const fs::path parent = folder / ".." / "calibration.yaml";
  if (fs::exists(here, ec)) return here;
  if (fs::exists(parent, ec)) return parent.lexically_normal();
  throw InputError("no calibration for stereo sequence '" + folder.string() + "': neither '" +
                   here.string() + "' nor '" + parent.lexically_normal().string() + "' exists");
}

msg::Image toImage(const cv::Mat& mat) {
  msg::Image img;
  img.width = static_cast<std::uint32_t>(mat.cols);
  img.height = static_cast<std::uint32_t>(mat.rows);
  img.encoding = mat.channels() == 1 ? "mono8" : "bgr8";
  img.step = img.width * static_cast<std::uint32_t>(mat.channels());
  img.data.resize(static_cast<std::size_t>(img.step) * img.height);
  for (int r = 0; r < mat.rows; ++r) {
    std::copy_n(mat.ptr<std::uint8_t>(r), img.step, img.data.data() + std::size_t(r) * img.step);
  }
  return img;
}

std::shared_ptr<msg::StereoFrame> makeStereoFrame(const StereoSequence& sequence, std::size_t frame,
                                                  bool color,
                                                  const msg::StereoCalibration& calibration) {
  cv::Mat left, right;
  sequence.read(frame, color, left, right);
  auto out = std::make_shared<msg::StereoFrame>();
  out->header.stamp = sequence.stamp(frame);
  out->header.frame_id = "camera";
  out->left = toImage(left);
  out->right = toImage(right);
  out->calibration = calibration;
  return out;
}

std::vector<std::size_t> selectFrames(std::size_t size, std::int64_t start, std::int64_t stride,
                                      std::int64_t max_frames) {
  if (stride < 1)
    throw InputError("param 'stride' must be at least 1, got " + std::to_string(stride));
  if (start < 0)
    throw InputError("param 'start' must not be negative, got " + std::to_string(start));
  std::vector<std::size_t> out;
  if (size == 0) return out;
  if (static_cast<std::uint64_t>(start) >= size) {
    throw InputError("param 'start' (" + std::to_string(start) +
                     ") is past the last frame of the sequence (" + std::to_string(size - 1) + ")");
  }
  for (std::size_t i = static_cast<std::size_t>(start); i < size; i += std::size_t(stride)) {
    if (max_frames >= 0 && out.size() >= static_cast<std::size_t>(max_frames)) break;
    out.push_back(i);
  }
  return out;
}

}  // namespace strata::drivers
