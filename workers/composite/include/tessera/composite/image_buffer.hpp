// One buffer of an Image: pixels it owns, as a std::vector, or pixels it
// borrows from memory another object keeps alive (a received message's
// payload, a shared-memory segment), so that a frame that arrives whole is
// composited where it lies instead of being copied out first.
//
// Reading never copies. Writing to a borrowed buffer (non-const data(),
// an element, resize) first copies its pixels into a buffer of its own:
// the memory lent is read-only, and nothing written can reach the sender.
// Memory lent for writing (a segment a readback fills for sending) is the
// exception: writes go into it, and only a change of size copies.
// A copy of a borrowed buffer borrows the same memory, for reading only.
#pragma once

#include <algorithm>
#include <cstddef>
#include <initializer_list>
#include <iterator>
#include <memory>
#include <utility>
#include <vector>

namespace tessera::composite {

template <typename T>
class ImageBuffer {
public:
    using value_type = T;
    using size_type = std::size_t;
    using difference_type = std::ptrdiff_t;
    using reference = T&;
    using const_reference = const T&;
    using pointer = T*;
    using const_pointer = const T*;
    using iterator = T*;
    using const_iterator = const T*;

    ImageBuffer() = default;
    explicit ImageBuffer(size_type count, const T& value = T()) : owned_(count, value) {}
    ImageBuffer(std::initializer_list<T> values) : owned_(values) {}
    template <std::input_iterator It>
    ImageBuffer(It first, It last) : owned_(first, last) {}
    // Takes the vector's storage; implicit, as a vector is what the buffer
    // was before it could borrow.
    ImageBuffer(std::vector<T> values) : owned_(std::move(values)) {}  // NOLINT

    // A copy reads what the original does, but never writes into memory
    // lent to the original; a buffer moved from is empty.
    ImageBuffer(const ImageBuffer& other)
        : owned_(other.owned_),
          view_(other.view_),
          view_size_(other.view_size_),
          keep_(other.keep_) {}
    ImageBuffer(ImageBuffer&& other) noexcept
        : owned_(std::move(other.owned_)),
          view_(std::exchange(other.view_, nullptr)),
          writable_(std::exchange(other.writable_, nullptr)),
          view_size_(std::exchange(other.view_size_, 0)),
          keep_(std::move(other.keep_)) {}
    ImageBuffer& operator=(const ImageBuffer& other) {
        if (this != &other) *this = ImageBuffer(other);
        return *this;
    }
    ImageBuffer& operator=(ImageBuffer&& other) noexcept {
        if (this != &other) {
            owned_ = std::move(other.owned_);
            other.owned_.clear();
            view_ = std::exchange(other.view_, nullptr);
            writable_ = std::exchange(other.writable_, nullptr);
            view_size_ = std::exchange(other.view_size_, 0);
            keep_ = std::move(other.keep_);
        }
        return *this;
    }
    ~ImageBuffer() = default;

    // `count` values at `data`, valid as long as `keep` is held.
    static ImageBuffer borrow(const T* data, size_type count, std::shared_ptr<const void> keep) {
        ImageBuffer buffer;
        buffer.view_ = data;
        buffer.view_size_ = count;
        buffer.keep_ = std::move(keep);
        return buffer;
    }

    // `count` values at `data` that writes go into, valid as long as
    // `keep` is held.
    static ImageBuffer lend(T* data, size_type count, std::shared_ptr<const void> keep) {
        ImageBuffer buffer = borrow(data, count, std::move(keep));
        buffer.writable_ = data;
        return buffer;
    }

    bool borrowed() const { return keep_ != nullptr; }
    // Borrowed memory that writes go into.
    bool lent() const { return writable_ != nullptr; }

    size_type size() const { return borrowed() ? view_size_ : owned_.size(); }
    bool empty() const { return size() == 0; }

    const T* data() const { return borrowed() ? view_ : owned_.data(); }
    T* data() {
        if (writable_) return writable_;
        own();
        return owned_.data();
    }
    const T& operator[](size_type i) const { return data()[i]; }
    T& operator[](size_type i) { return data()[i]; }
    const T& front() const { return data()[0]; }
    T& front() { return data()[0]; }
    const T& back() const { return data()[size() - 1]; }
    T& back() { return data()[size() - 1]; }

    const_iterator begin() const { return data(); }
    const_iterator end() const { return data() + size(); }
    const_iterator cbegin() const { return begin(); }
    const_iterator cend() const { return end(); }
    iterator begin() { return data(); }
    iterator end() { return data() + size(); }

    void resize(size_type count) {
        if (writable_ && count == view_size_) return;
        own();
        owned_.resize(count);
    }
    void resize(size_type count, const T& value) {
        own();
        owned_.resize(count, value);
    }
    void reserve(size_type count) {
        own();
        owned_.reserve(count);
    }
    // Lets go of borrowed memory too.
    void clear() {
        drop_borrow();
        owned_.clear();
    }
    void assign(size_type count, const T& value) {
        drop_borrow();
        owned_.assign(count, value);
    }
    template <std::input_iterator It>
    void assign(It first, It last) {
        // The source may be this very buffer's borrowed memory: copy first.
        std::vector<T> values(first, last);
        drop_borrow();
        owned_ = std::move(values);
    }
    void push_back(const T& value) {
        own();
        owned_.push_back(value);
    }
    void pop_back() {
        own();
        owned_.pop_back();
    }
    template <std::input_iterator It>
    iterator insert(const_iterator position, It first, It last) {
        const auto at = position - data();
        own();
        const auto inserted = owned_.insert(owned_.begin() + at, first, last);
        return owned_.data() + (inserted - owned_.begin());
    }

    friend bool operator==(const ImageBuffer& a, const ImageBuffer& b) {
        return std::equal(a.begin(), a.end(), b.begin(), b.end());
    }
    friend bool operator==(const ImageBuffer& a, const std::vector<T>& b) {
        return std::equal(a.begin(), a.end(), b.begin(), b.end());
    }

private:
    void own() {
        if (!borrowed()) return;
        owned_.assign(view_, view_ + view_size_);
        drop_borrow();
    }
    void drop_borrow() {
        keep_.reset();
        view_ = nullptr;
        writable_ = nullptr;
        view_size_ = 0;
    }

    std::vector<T> owned_;
    const T* view_ = nullptr;
    T* writable_ = nullptr;  // view_ when lent for writing
    size_type view_size_ = 0;
    std::shared_ptr<const void> keep_;
};

}  // namespace tessera::composite
