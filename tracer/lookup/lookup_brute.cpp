// brute: every entry tested against the point; the oracle of every test.
#include "lookup/lookup.h"

namespace hbig {
namespace {

class BruteLookup final : public Lookup {
public:
    explicit BruteLookup(std::span<const Box> entries) : entries_(entries.begin(), entries.end())
    {
        validate_entries(entries_);
        stats_.memory_bytes = entries_.size() * sizeof(Box);
    }
    bool rebuild(std::span<const Box> entries, const LookupOptions&) override
    {
        validate_entries(entries);
        entries_.assign(entries.begin(), entries.end());
        stats_.memory_bytes = entries_.size() * sizeof(Box);
        return true;
    }
    const std::string& name() const override { return name_; }
    void candidates(Vec3 p, std::vector<std::uint32_t>& out) const override
    {
        for (std::size_t i = 0; i < entries_.size(); ++i)
            if (entries_[i].contains(p)) out.push_back(std::uint32_t(i));
    }
    bool exact() const override { return true; }
    const LookupStats& stats() const override { return stats_; }

private:
    std::string name_ = "brute";
    std::vector<Box> entries_;
    LookupStats stats_;
};

}  // namespace

std::unique_ptr<Lookup> make_brute_lookup(std::uint32_t, std::span<const Box> entries, const LookupOptions&)
{
    return std::make_unique<BruteLookup>(entries);
}

}  // namespace hbig
