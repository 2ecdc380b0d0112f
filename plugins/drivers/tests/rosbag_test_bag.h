// Test-only helpers for driver.rosbag: serializers of the message types the driver decodes
// (ROS1 serialization, see rosbag_decode.h), the connection header of each, and temporary
// files. The bags themselves are written with strata::formats::RosbagWriter
// (strata/formats/rosbag.h), which tests of damage cut or patch at the offsets it reports.
#pragma once

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "rosbag_decode.h"
#include "strata/formats/rosbag.h"
#include "strata/message.h"

namespace strata::drivers::testbag {

// Little-endian serialization into a byte string.
class Bytes {
 public:
  Bytes& u8(std::uint8_t v) { return raw(&v, 1); }
  Bytes& u32(std::uint32_t v) { return raw(&v, 4); }
  Bytes& u64(std::uint64_t v) { return raw(&v, 8); }
  Bytes& f32(float v) { return raw(&v, 4); }
  Bytes& f64(double v) { return raw(&v, 8); }
  Bytes& time(Time t) {
    return u32(static_cast<std::uint32_t>(t / kNanosPerSecond))
        .u32(static_cast<std::uint32_t>(t % kNanosPerSecond));
  }
  Bytes& str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    s_ += s;
    return *this;
  }
  Bytes& header(std::uint32_t seq, Time stamp, const std::string& frame) {
    return u32(seq).time(stamp).str(frame);
  }
  Bytes& raw(const void* p, std::size_t n) {
    s_.append(static_cast<const char*>(p), n);
    return *this;
  }
  Bytes& append(const std::string& s) {
    s_ += s;
    return *this;
  }
  const std::string& str() const { return s_; }

 private:
  std::string s_;
};

// ROS1 payloads of the decoded types.
inline std::string laserScan(std::uint32_t seq, Time stamp, const std::vector<float>& ranges,
                             const std::string& frame = "laser") {
  Bytes b;
  b.header(seq, stamp, frame)
      .f32(-1.5f)
      .f32(1.5f)
      .f32(ranges.size() > 1 ? 3.0f / (ranges.size() - 1) : 0.f);
  b.f32(0.001f).f32(0.1f).f32(0.05f).f32(30.f);
  b.u32(static_cast<std::uint32_t>(ranges.size()));
  for (float r : ranges) b.f32(r);
  b.u32(0);  // no intensities
  return b.str();
}
inline std::string odometry(std::uint32_t seq, Time stamp, double x, double y, double yaw,
                            double vx = 0.0, double wz = 0.0) {
  Bytes b;
  b.header(seq, stamp, "odom").str("base_link");
  b.f64(x).f64(y).f64(0.0);
  b.f64(0.0).f64(0.0).f64(std::sin(yaw / 2)).f64(std::cos(yaw / 2));
  for (int i = 0; i < 36; ++i) b.f64(0.0);
  b.f64(vx).f64(0.0).f64(0.0).f64(0.0).f64(0.0).f64(wz);
  for (int i = 0; i < 36; ++i) b.f64(0.0);
  return b.str();
}
inline std::string tfMessage(Time stamp, const std::string& parent, const std::string& child,
                             double x, double y, double yaw) {
  Bytes b;
  b.u32(1).header(0, stamp, parent).str(child);
  b.f64(x).f64(y).f64(0.0);
  b.f64(0.0).f64(0.0).f64(std::sin(yaw / 2)).f64(std::cos(yaw / 2));
  return b.str();
}
inline std::string image(Time stamp, std::uint32_t w, std::uint32_t h, const std::string& enc,
                         std::uint32_t channels, const std::string& frame = "camera") {
  Bytes b;
  b.header(0, stamp, frame).u32(h).u32(w).str(enc).u8(0).u32(w * channels);
  std::string data(static_cast<std::size_t>(w) * h * channels, '\0');
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<char>(i % 251);
  b.str(data);
  return b.str();
}
inline std::string compressedImage(Time stamp, const std::string& format,
                                   const std::string& encoded,
                                   const std::string& frame = "camera") {
  return Bytes().header(0, stamp, frame).str(format).str(encoded).str();
}

// The connection header of a decoded type on `topic`.
inline formats::RosbagConnectionHeader connectionOf(const std::string& topic,
                                                    const RosMessageType& type) {
  return {topic, type.name, type.md5sum, "# test\n", "", false};
}
inline formats::RosbagConnectionHeader connectionOf(const std::string& topic,
                                                    const std::string& type,
                                                    const std::string& md5sum) {
  return {topic, type, md5sum, "# test\n", "", false};
}

// A fresh path in the temporary folder, "rosbag_TAG_PID_N.bag".
inline std::filesystem::path tempPath(const std::string& tag) {
  static int n = 0;
  return std::filesystem::temp_directory_path() /
         ("rosbag_" + tag + "_" + std::to_string(getpid()) + "_" + std::to_string(n++) + ".bag");
}

inline std::filesystem::path writeTemp(const std::string& bytes, const std::string& tag) {
  const auto p = tempPath(tag);
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

inline std::string readBytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace strata::drivers::testbag
