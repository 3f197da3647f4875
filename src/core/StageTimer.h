// Wall-clock timing of named pipeline stages, printed as a table at the end of a run.
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace aniso {

class StageTimer {
public:
    /// Times one stage while in scope: `{ auto t = timer.scope("neighbours"); ... }`.
    class Scope {
    public:
        Scope(StageTimer& timer, std::string name);
        ~Scope();
        Scope(const Scope&) = delete;
        Scope& operator=(const Scope&) = delete;
    private:
        StageTimer& mTimer;
        std::string mName;
        std::chrono::steady_clock::time_point mStart;
    };

    Scope scope(std::string name) { return Scope(*this, std::move(name)); }
    /// Called as each scope ends, with its stage and seconds (progress and timing callbacks).
    using Listener = std::function<void(const std::string& stage, double seconds)>;
    /// Sets the listener (empty: none); returns the one before.
    Listener setListener(Listener listener) {
        std::swap(listener, mListener);
        return listener;
    }
    /// Adds seconds to a stage (stages with the same name add up, in first-seen order).
    void add(const std::string& name, double seconds);
    /// Adds every stage of another timer.
    void merge(const StageTimer& other);
    double seconds(const std::string& name) const;  ///< 0 for an unknown stage
    double total() const;
    const std::vector<std::pair<std::string, double>>& stages() const { return mStages; }
    /// A fixed-width table: stage, seconds, share of the total.
    std::string table() const;

private:
    std::vector<std::pair<std::string, double>> mStages;
    Listener mListener;
};

}  // namespace aniso
