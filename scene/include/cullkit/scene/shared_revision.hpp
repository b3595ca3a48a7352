#pragma once
// A revision number that observers (a Culler) hold on to without pointing at its owner: the
// counter lives on the heap, follows its owner through moves and outlives it while observed.
#include <atomic>
#include <cstdint>
#include <memory>

namespace cullkit {

/// Revision counter shared with observers. A copy is a new owner with its own counter (same
/// value); a move hands the counter over (observers follow the moved-to owner); assigning over
/// an owner bumps the counter it had, so observers of the replaced content see a change.
class SharedRevision {
 public:
  /// Counter read by observers (relaxed loads; increments are relaxed too).
  using Counter = std::atomic<std::uint64_t>;

  /// A fresh counter at revision 0.
  SharedRevision();
  /// A new counter with the same value as `other`.
  SharedRevision(const SharedRevision& other);
  /// Takes `other`'s counter; `other` is left without one (value 0, bump() does nothing).
  SharedRevision(SharedRevision&& other) noexcept;
  /// Sets this owner's counter past both values (its observers see a change).
  SharedRevision& operator=(const SharedRevision& other);
  /// Bumps this owner's counter (its observers see a change), then takes `other`'s.
  SharedRevision& operator=(SharedRevision&& other) noexcept;
  /// Releases this owner's share of the counter (observers keep theirs).
  ~SharedRevision();

  /// Advances the revision (no-op on a moved-from owner).
  void bump() noexcept;
  /// Current revision (0 on a moved-from owner).
  [[nodiscard]] std::uint64_t value() const noexcept;
  /// The counter, for observers that must not keep a pointer to the owner (null when moved from).
  [[nodiscard]] std::shared_ptr<const Counter> observe() const noexcept { return counter_; }

 private:
  std::shared_ptr<Counter> counter_;
};

}  // namespace cullkit
