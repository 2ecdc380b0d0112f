#include "rosbag_driver.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "strata_drivers_schemas.h"

namespace strata::drivers {
namespace {

// A damaged bag can produce thousands of warnings; the first ones say what is wrong, the
// counters and the summary in finish() say how much.
constexpr std::size_t kMaxLoggedWarnings = 20;
constexpr std::size_t kMaxLoggedBackwards = 5;

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out.empty() ? "(none)" : out;
}

std::string_view withoutSlash(std::string_view frame) {
  return !frame.empty() && frame.front() == '/' ? frame.substr(1) : frame;
}

// A topic param's default, as the schema declares it: a missing default topic only silences
// its port, while a topic the user named must be in the bag.
std::string schemaDefaultTopic(const std::string& param) {
  static const nlohmann::json schema = nlohmann::json::parse(strata_schemas::driver_rosbag);
  return schema.at("properties").at(param).at("default").get<std::string>();
}

}  // namespace

StageSpec RosbagDriver::spec() {
  StageSpec s;
  s.type = "driver.rosbag";
  s.summary =
      "Plays a ROS1 bag (2.0; none/bz2/lz4 chunks) in bag order: scans, odometry, images, tf";
  s.outputs = {
      portSpec(kScan, "sensor_msgs/LaserScan of scan_topic"),
      portSpec(
          kOdom,
          "nav_msgs/Odometry of odom_topic, or odom_frame -> base_frame from tf (odom_from_tf)"),
      portSpec(kImage, "sensor_msgs/Image and CompressedImage of image_topics"),
      portSpec(kTf, false, "each transform of tf_topic"),
  };
  s.params_schema = strata_schemas::driver_rosbag;
  s.probe.param = "path";
  s.probe.magic = {"#ROSBAG V"};  // every version: the reader names one it cannot read
  s.probe.extensions = {".bag"};
  return s;
}

void RosbagDriver::warnLimited(const std::string& text) {
  if (warnings_logged_ < kMaxLoggedWarnings) {
    ctx_->log().warn("{}", text);
  } else if (warnings_logged_ == kMaxLoggedWarnings) {
    ctx_->log().warn("further warnings are counted but not logged");
  }
  ++warnings_logged_;
}

void RosbagDriver::configure(StageContext& ctx) {
  ctx_ = &ctx;
  const Params& p = ctx.params();
  strict_ = p.get<bool>("strict");
  odom_frame_ = p.get<std::string>("odom_frame");
  base_frame_ = p.get<std::string>("base_frame");

  scan_out_ = ctx.output(kScan);
  odom_out_ = ctx.output(kOdom);
  image_out_ = ctx.output(kImage);
  tf_out_ = ctx.output(kTf);
  scans_counter_ = &ctx.counter("scans");
  odom_counter_ = &ctx.counter("odometry");
  image_counter_ = &ctx.counter("images");
  tf_counter_ = &ctx.counter("transforms");
  malformed_counter_ = &ctx.counter("malformed_messages");
  backwards_counter_ = &ctx.counter("stamps_backwards");
  bag_warnings_counter_ = &ctx.counter("bag_warnings");

  formats::RosbagReader::Options options;
  options.strict = strict_;
  options.warn = [this](const std::string& text) {
    bag_warnings_counter_->add();
    warnLimited(text);
  };
  reader_ = std::make_unique<formats::RosbagReader>(ctx.inputPath(p.get<std::string>("path")),
                                                    std::move(options));
  routes_.assign(reader_->connections().size(), Route{});

  const std::string scan_topic = p.get<std::string>("scan_topic");
  const std::string odom_topic = p.get<std::string>("odom_topic");
  const std::string tf_topic = p.get<std::string>("tf_topic");
  const auto image_topics = p.get<std::vector<std::string>>("image_topics");

  route("scan_topic", scan_topic, schemaDefaultTopic("scan_topic"), {kRosLaserScan}, Role::kScan);
  for (const auto& topic : image_topics) {
    if (topic.empty()) throw InputError("param 'image_topics': an empty topic name");
    route("image_topics", topic, "", {kRosImage, kRosCompressedImage}, Role::kImage);
  }
  // tf/tfMessage is the ROS Groovy-era name of the same layout and md5sum.
  const bool tf_present = route("tf_topic", tf_topic, schemaDefaultTopic("tf_topic"),
                                {kRosTfMessage, {"tf/tfMessage", kRosTfMessage.md5sum}}, Role::kTf);

  // odom_from_tf: "auto", true or false (the schema allows nothing else).
  const auto mode = p.get<nlohmann::json>("odom_from_tf");
  const bool odom_in_bag = !odom_topic.empty() && !reader_->connectionsOf(odom_topic).empty();
  if (mode.is_boolean()) {
    odom_from_tf_ = mode.get<bool>();
    if (odom_from_tf_ && !tf_present) {
      throw InputError("param 'odom_from_tf' is true but tf_topic '" + tf_topic +
                       "' is not in the bag " + reader_->path().string() +
                       " (topics: " + joined(reader_->topics()) + ")");
    }
  } else {
    odom_from_tf_ = !odom_in_bag && tf_present;
  }
  if (odom_from_tf_) {
    ctx.log().info("odom: from the {} -> {} transforms on {}{}", odom_frame_, base_frame_, tf_topic,
                   odom_in_bag ? " (odom_from_tf: true; " + odom_topic + " is not played)" : "");
  } else {
    route("odom_topic", odom_topic, schemaDefaultTopic("odom_topic"), {kRosOdometry}, Role::kOdom);
  }
  if (!image_topics.empty() && !image_out_.connected()) {
    ctx.log().info("image_topics are set but the image port is not wired");
  }
}

bool RosbagDriver::route(const std::string& param, const std::string& topic,
                         const std::string& fallback, const std::vector<RosMessageType>& accepted,
                         Role role) {
  if (topic.empty()) return false;
  const auto connections = reader_->connectionsOf(topic);
  if (connections.empty()) {
    if (!fallback.empty() && topic == fallback) {
      ctx_->log().info("{}: no topic {} (the default of {}); that port stays silent",
                       reader_->path().string(), topic, param);
      return false;
    }
    throw InputError(reader_->path().string() + ": param '" + param + "': topic '" + topic +
                     "' is not in the bag; its topics are " + joined(reader_->topics()));
  }
  std::size_t slot = topic_names_.size();
  for (std::size_t i = 0; i < topic_names_.size(); ++i) {
    if (topic_names_[i] == topic) slot = i;
  }
  if (slot == topic_names_.size()) {
    topic_names_.push_back(topic);
    topic_counts_.push_back(0);
  }
  for (const formats::RosbagConnection* c : connections) {
    const RosMessageType* match = nullptr;
    for (const auto& t : accepted) {
      if (c->type == t.name && c->md5sum == t.md5sum) match = &t;
    }
    if (match == nullptr) {
      std::string expected;
      for (const auto& t : accepted) {
        expected +=
            std::string(expected.empty() ? "" : " or ") + t.name + " (md5sum " + t.md5sum + ")";
      }
      throw InputError(reader_->path().string() + ": topic '" + topic + "' (param '" + param +
                       "'): expected " + expected + ", the bag has " +
                       (c->type.empty() ? "no type" : c->type) + " (md5sum " +
                       (c->md5sum.empty() ? "none" : c->md5sum) + ")");
    }
    Role r = role;
    if (role == Role::kImage && std::string(match->name) == kRosCompressedImage.name) {
      r = Role::kCompressedImage;
    }
    routes_[c->index] = {r, slot};
  }
  return true;
}

bool RosbagDriver::produce() {
  formats::RosbagMessageView m;
  while (reader_->next(m)) {
    if (handle(m)) return true;
  }
  return false;
}

double RosbagDriver::progress() const { return reader_ ? reader_->progress() : -1.0; }

void RosbagDriver::checkOrder(Order& order, Time stamp, const std::string& topic) {
  if (order.last && stamp < *order.last) {
    ++backwards_;
    backwards_counter_->add();
    if (backwards_ <= kMaxLoggedBackwards) {
      ctx_->log().warn("{}: {} stamp on {} goes back {:.6f} s; kept in bag order",
                       reader_->path().string(), order.port, topic, toSeconds(*order.last - stamp));
    }
  }
  order.last = stamp;
}

void RosbagDriver::malformed(const formats::RosbagMessageView& m, const Route& r,
                             const std::string& reason) {
  const std::string text = reader_->path().string() + ": topic " + m.connection->topic +
                           " message #" + std::to_string(topic_counts_[r.topic]) +
                           " (chunk at offset " + std::to_string(m.chunk_offset) + "): " + reason;
  if (strict_) throw InputError(text);
  ++malformed_;
  malformed_counter_->add();
  warnLimited(text + " (message skipped)");
}

template <class M, class Decode>
bool RosbagDriver::emitDecoded(const formats::RosbagMessageView& m, const OutputPort<M>& port,
                               Order& order, std::size_t& count, Counter& counter, Decode decode) {
  if (!port.connected()) return false;
  auto out = std::make_shared<M>();
  decode(m.data, m.size, *out);
  checkOrder(order, out->header.stamp, m.connection->topic);
  ++count;
  counter.add();
  port.emit(std::move(out));
  return true;
}

bool RosbagDriver::handle(const formats::RosbagMessageView& m) {
  if (m.connection->index >= routes_.size()) return false;  // a connection not in the index
  const Route& r = routes_[m.connection->index];
  if (r.role == Role::kIgnore) return false;
  bool emitted = false;
  try {
    switch (r.role) {
      case Role::kScan:
        emitted = emitDecoded(m, scan_out_, scan_order_, scans_, *scans_counter_, decodeLaserScan);
        break;
      case Role::kOdom:
        emitted = emitDecoded(m, odom_out_, odom_order_, odoms_, *odom_counter_, decodeOdometry);
        break;
      case Role::kImage:
        emitted = emitDecoded(m, image_out_, image_order_, images_, *image_counter_, decodeImage);
        break;
      case Role::kCompressedImage:
        emitted = emitDecoded(m, image_out_, image_order_, images_, *image_counter_,
                              decodeCompressedImage);
        break;
      case Role::kTf: {
        const bool want_odom = odom_from_tf_ && odom_out_.connected();
        if (!tf_out_.connected() && !want_odom) break;
        decodeTfMessage(m.data, m.size, transforms_);
        for (const RosTransform& t : transforms_) {
          if (tf_out_.connected()) {
            auto out = std::make_shared<msg::Transform>();
            out->header = t.header;
            out->child_frame_id = t.child_frame_id;
            out->transform = Eigen::Isometry3d::Identity();
            out->transform.linear() = t.rotation.normalized().toRotationMatrix();
            out->transform.translation() = t.translation;
            checkOrder(tf_order_, out->header.stamp, m.connection->topic);
            ++transforms_out_;
            tf_counter_->add();
            tf_out_.emit(std::move(out));
            emitted = true;
          }
          if (want_odom && withoutSlash(t.header.frame_id) == withoutSlash(odom_frame_) &&
              withoutSlash(t.child_frame_id) == withoutSlash(base_frame_)) {
            auto odom = std::make_shared<msg::Odometry>();
            odom->header.stamp = t.header.stamp;
            odom->header.frame_id = odom_frame_;
            odom->child_frame_id = base_frame_;
            const Eigen::Quaterniond& q = t.rotation;
            odom->pose = {t.translation.x(), t.translation.y(), yawOf(q.x(), q.y(), q.z(), q.w())};
            checkOrder(odom_order_, odom->header.stamp, m.connection->topic);
            ++odoms_;
            odom_counter_->add();
            odom_out_.emit(std::move(odom));
            emitted = true;
          }
        }
        break;
      }
      case Role::kIgnore:
        break;
    }
  } catch (const RosDecodeError& e) {
    malformed(m, r, e.what());
  }
  ++topic_counts_[r.topic];
  return emitted;
}

nlohmann::json RosbagDriver::summary() const {
  if (!reader_) return nullptr;
  struct Topic {
    std::string type;
    std::uint64_t messages = 0;
    Time first = 0, last = 0;
  };
  std::map<std::string, Topic> topics;
  for (const formats::RosbagConnection& c : reader_->connections()) {
    Topic& t = topics[c.topic];
    if (t.type.empty()) t.type = c.type;
    if (c.messages > 0) {
      t.first = t.messages == 0 ? c.first : std::min(t.first, c.first);
      t.last = t.messages == 0 ? c.last : std::max(t.last, c.last);
    }
    t.messages += c.messages;
  }
  nlohmann::json list = nlohmann::json::array();
  for (const auto& [name, t] : topics) {
    list.push_back({{"name", name},
                    {"type", t.type},
                    {"messages", t.messages},
                    {"first", toSeconds(t.first)},
                    {"last", toSeconds(t.last)}});
  }
  nlohmann::json s = {{"format", "ROS bag 2.0"},
                      {"compression", reader_->compression()},
                      {"chunks", reader_->chunkCount()},
                      {"indexed", reader_->indexed()},
                      {"topics", list},
                      {"start", toSeconds(reader_->start())},
                      {"end", toSeconds(reader_->end())},
                      {"duration", toSeconds(reader_->end() - reader_->start())}};
  if (reader_->truncatedAt()) s["truncated_at"] = *reader_->truncatedAt();
  return s;
}

void RosbagDriver::finish() {
  if (!reader_) return;
  const std::string path = reader_->path().string();
  ctx_->log().info("{}: {} messages read; {} scans, {} odometry, {} images, {} transforms emitted",
                   path, reader_->messagesRead(), scans_, odoms_, images_, transforms_out_);
  if (backwards_ > 0) {
    ctx_->log().warn("{}: {} header stamps went backwards (kept in bag order)", path, backwards_);
  }
  if (malformed_ > 0) {
    ctx_->log().warn("{}: {} malformed messages skipped", path, malformed_);
  }
  if (reader_->damagedChunks() > 0) {
    ctx_->log().warn("{}: {} chunks lost to damaged data", path, reader_->damagedChunks());
  }
}

}  // namespace strata::drivers
