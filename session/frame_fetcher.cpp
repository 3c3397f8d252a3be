#include "session/frame_fetcher.h"

#include <chrono>
#include <exception>

namespace twinlabel {
namespace {

// Decodes one frame on the worker, timing it; a decoder that throws becomes an error message.
FetchedFrame Fetch(const FrameFetcher::FetchFn& fetch, int64_t index) {
  FetchedFrame result;
  result.index = index;
  const auto start = std::chrono::steady_clock::now();
  try {
    StatusOr<cv::Mat> frame = fetch(index);
    if (frame.ok()) result.image = std::move(frame).value();
    else result.error = frame.status().message();
  } catch (const std::exception& e) {
    result.error = std::string("decoder error: ") + e.what();
  }
  result.decode_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace

FrameFetcher::FrameFetcher(FetchFn fetch)
    : worker_([fetch = std::move(fetch)](int64_t index) { return Fetch(fetch, index); }) {}

std::optional<FetchedFrame> FrameFetcher::Poll() {
  auto done = worker_.Poll();
  if (!done) return std::nullopt;
  done->result.request_id = done->request_id;
  return std::move(done->result);
}

}  // namespace twinlabel
