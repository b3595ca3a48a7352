// SharedRevision: copy = new counter, move = hand-over, assignment bumps the replaced counter.
#include <cullkit/scene/shared_revision.hpp>

#include <algorithm>
#include <utility>

namespace cullkit {

SharedRevision::SharedRevision() : counter_(std::make_shared<Counter>(0)) {}

SharedRevision::SharedRevision(const SharedRevision& other)
    : counter_(std::make_shared<Counter>(other.value())) {}

SharedRevision::SharedRevision(SharedRevision&& other) noexcept : counter_(std::move(other.counter_)) {}

SharedRevision& SharedRevision::operator=(const SharedRevision& other) {
  if (this == &other) return *this;
  const std::uint64_t v = std::max(value(), other.value()) + 1;
  if (counter_) {
    counter_->store(v, std::memory_order_relaxed);
  } else {
    counter_ = std::make_shared<Counter>(v);
  }
  return *this;
}

SharedRevision& SharedRevision::operator=(SharedRevision&& other) noexcept {
  if (this == &other) return *this;
  if (counter_) counter_->fetch_add(1, std::memory_order_relaxed);  // observers of the old content
  counter_ = std::move(other.counter_);
  return *this;
}

SharedRevision::~SharedRevision() = default;

void SharedRevision::bump() noexcept {
  if (counter_) counter_->fetch_add(1, std::memory_order_relaxed);
}

std::uint64_t SharedRevision::value() const noexcept {
  return counter_ ? counter_->load(std::memory_order_relaxed) : 0;
}

}  // namespace cullkit
