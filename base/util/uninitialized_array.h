// A fixed-size array whose elements start uninitialised, for the builder's large work arrays
// (reference pool, staging, sort scratch, nodes), every element of which is written before
// it is read. A std::vector would fill them all first, one serial pass over hundreds of MB
// before the build starts; left alone, each page is first touched by the code that uses it,
// in parallel where that code runs in parallel, and slack never used is never touched.
#pragma once

#include "util/check.h"

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <new>
#include <type_traits>

namespace util {

template <typename T>
class UninitializedArray {
    // Storage from malloc holds such objects without a constructor run (implicit lifetime).
    static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>,
                  "only for plain data");

public:
    UninitializedArray() = default;
    explicit UninitializedArray(size_t n) { reset(n); }

    // Discards the contents and holds n uninitialised elements.
    void reset(size_t n) {
        data_.reset();
        size_ = 0;
        if (n == 0) return;
        void* p = std::malloc(n * sizeof(T));
        if (!p) throw std::bad_alloc();
        data_.reset(static_cast<T*>(p));
        size_ = n;
    }

    size_t size() const { return size_; }
    T* data() { return data_.get(); }
    const T* data() const { return data_.get(); }
    T& operator[](size_t i) {
        SBVH_DCHECK(i < size_);
        return data_.get()[i];
    }
    const T& operator[](size_t i) const {
        SBVH_DCHECK(i < size_);
        return data_.get()[i];
    }
    T* begin() { return data(); }
    T* end() { return data() + size_; }

private:
    struct Free {
        void operator()(T* p) const { std::free(p); }
    };
    std::unique_ptr<T, Free> data_;
    size_t size_ = 0;
};

}  // namespace util
