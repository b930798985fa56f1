#pragma once
// A tiny posed sequence and a scripted chat client for the VLM steps' tests (no network).

#include <Eigen/Geometry>
#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "fungraph/io/sequence.h"
#include "fungraph/llm/chat_client.h"

namespace fungraph::graph::testing {

// Frames of a camera at `positions` (world = camera frame axes: looking along +z), 640 x 480,
// frame ids "0", "1", ...
class TinySequence : public io::Sequence {
 public:
  explicit TinySequence(std::vector<Eigen::Vector3d> positions) {
    for (size_t i = 0; i < positions.size(); ++i) {
      FrameInfo f;
      f.frame_id = std::to_string(i);
      f.intrinsics = {640, 480, 500, 500, 320, 240};
      f.world_from_cam = Eigen::Translation3d(positions[i]) * Eigen::Isometry3d::Identity();
      infos_.push_back(f);
    }
  }
  std::string name() const override { return "tiny"; }
  size_t size() const override { return infos_.size(); }
  const FrameInfo& info(size_t i) const override { return infos_.at(i); }
  Frame Load(size_t i) const override {
    ++loads;
    return {infos_.at(i), cv::Mat(480, 640, CV_8UC3, cv::Scalar(40, 40, 40)), cv::Mat()};
  }
  const std::vector<SkippedFrame>& skipped() const override { return skipped_; }
  mutable int loads = 0;

 private:
  std::vector<FrameInfo> infos_;
  std::vector<SkippedFrame> skipped_;
};

// Answers every request with the next of `replies` (the last one repeats).
class ScriptedChat : public llm::ChatClient {
 public:
  explicit ScriptedChat(std::string reply) : replies_{std::move(reply)} {}
  explicit ScriptedChat(std::vector<std::string> replies) : replies_(std::move(replies)) {}
  llm::ChatReply Complete(const llm::ChatRequest& request) override {
    requests.push_back(request);
    return {replies_.at(std::min(requests.size(), replies_.size()) - 1)};
  }
  std::vector<llm::ChatRequest> requests;

 private:
  std::vector<std::string> replies_;
};

// The first image of a request's last message, decoded (BGR).
inline cv::Mat RequestImage(const llm::ChatRequest& request) {
  const std::string& bytes = request.messages.back().images.at(0).bytes;
  return cv::imdecode(std::vector<uchar>(bytes.begin(), bytes.end()), cv::IMREAD_COLOR);
}

}  // namespace fungraph::graph::testing
