// Terrell pipeline: Memo, the one cache type of the renderer. It keeps one value and the key it
// was made for; asked again for the same key it returns the kept value, for another key it
// makes a new one. Keys compare with ==. Used for the frame plan's parts (face sizes, atlas,
// sphere, ...) and the GL resources made from a request's inputs (Doppler table, environment).
#pragma once

#include <optional>
#include <utility>

namespace terrell::pipeline {

template <class Key, class Value>
class Memo {
 public:
  bool holds(const Key& key) const { return key_.has_value() && *key_ == key; }
  bool empty() const { return !key_.has_value(); }

  // The value for `key`: the kept one when it was made for `key`, else make()'s (kept from now
  // on). *made tells which.
  template <class Make>
  const Value& get(const Key& key, Make&& make, bool* made = nullptr) {
    const bool fresh = !holds(key);
    if (fresh) set(key, std::forward<Make>(make)());
    if (made != nullptr) *made = fresh;
    return value_;
  }

  Value& set(const Key& key, Value value) {
    value_ = std::move(value);
    key_ = key;
    return value_;
  }
  void clear() {
    key_.reset();
    value_ = Value{};
  }

  const Value& value() const { return value_; }
  Value& value() { return value_; }

 private:
  std::optional<Key> key_;
  Value value_{};
};

}  // namespace terrell::pipeline
