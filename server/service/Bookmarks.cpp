#include "server/service/Bookmarks.h"

#include <boost/json.hpp>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <sstream>

namespace glyphcast::service {

namespace json = boost::json;
namespace fs = std::filesystem;

namespace {

protocol::Error bad(std::string message) { return protocol::Error{protocol::ErrorCode::BadRequest, std::move(message)}; }

} // namespace

BookmarkStore::BookmarkStore(fs::path file, std::function<void(const std::string&)> log) : file_(std::move(file)), log_(std::move(log)) {
    if (file_.empty()) return;
    std::error_code ec;
    if (!fs::exists(file_, ec)) return;
    std::ifstream in(file_);
    std::stringstream text;
    text << in.rdbuf();
    try {
        const json::value v = json::parse(text.str());
        for (const auto& [dataset, marks] : v.at("datasets").as_object())
            for (const json::value& m : marks.as_array()) {
                const json::object& o = m.as_object();
                const json::value& view = o.at("view");
                if (!view.is_object() && !view.is_string()) throw std::runtime_error("a bookmark's view is neither an object nor a string");
                Bookmark b{std::string(o.at("name").as_string()), json::serialize(view), o.at("saved").to_number<std::int64_t>()};
                if (b.name.empty() || b.name.size() > kMaxNameBytes || b.view.size() > kMaxViewBytes) throw std::runtime_error("a bookmark past the limits");
                std::vector<Bookmark>& list = byDataset_[std::string(dataset)];
                if (list.size() < kMaxPerDataset) list.push_back(std::move(b));
            }
    } catch (const std::exception& e) {
        byDataset_.clear();
        const fs::path aside = file_.string() + ".bad";
        fs::rename(file_, aside, ec);
        if (log_) log_("bookmarks: " + file_.string() + " is unreadable (" + e.what() + "); set aside as " + aside.string() + ", starting empty");
    }
}

std::vector<Bookmark> BookmarkStore::list(const std::string& dataset) const {
    std::lock_guard lock(mutex_);
    const auto it = byDataset_.find(dataset);
    return it == byDataset_.end() ? std::vector<Bookmark>{} : it->second;
}

std::optional<protocol::Error> BookmarkStore::put(const std::string& dataset, const std::string& name, const std::string& viewJson) {
    if (name.empty() || name.size() > kMaxNameBytes) return bad("a bookmark's name must be 1.." + std::to_string(kMaxNameBytes) + " bytes");
    if (viewJson.size() > kMaxViewBytes) return bad("a bookmark's view must be at most " + std::to_string(kMaxViewBytes) + " bytes of JSON");
    boost::system::error_code ec;
    json::parse_options options;
    options.max_depth = 8;
    const json::value view = json::parse(viewJson, ec, {}, options);
    if (ec || !(view.is_object() || view.is_string())) return bad("a bookmark's \"view\" must be a JSON object or string");
    const std::int64_t now = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
    std::lock_guard lock(mutex_);
    std::vector<Bookmark>& list = byDataset_[dataset];
    const auto same = std::find_if(list.begin(), list.end(), [&](const Bookmark& b) { return b.name == name; });
    if (same != list.end()) {
        same->view = json::serialize(view);
        same->savedUnixMs = now;
    } else {
        if (list.size() >= kMaxPerDataset)
            return bad("a data set keeps at most " + std::to_string(kMaxPerDataset) + " bookmarks: delete one first");
        list.push_back({name, json::serialize(view), now});
    }
    save();
    return std::nullopt;
}

bool BookmarkStore::remove(const std::string& dataset, const std::string& name) {
    std::lock_guard lock(mutex_);
    const auto it = byDataset_.find(dataset);
    if (it == byDataset_.end()) return false;
    std::vector<Bookmark>& list = it->second;
    const auto gone = std::remove_if(list.begin(), list.end(), [&](const Bookmark& b) { return b.name == name; });
    if (gone == list.end()) return false;
    list.erase(gone, list.end());
    if (list.empty()) byDataset_.erase(it);
    save();
    return true;
}

void BookmarkStore::save() const {
    if (file_.empty()) return;
    json::object datasets;
    for (const auto& [dataset, list] : byDataset_) {
        json::array marks;
        for (const Bookmark& b : list) marks.push_back(json::object{{"name", b.name}, {"view", json::parse(b.view)}, {"saved", b.savedUnixMs}});
        datasets[dataset] = std::move(marks);
    }
    std::error_code ec;
    fs::create_directories(file_.parent_path(), ec);
    const fs::path tmp = file_.string() + ".tmp";
    {
        std::ofstream out(tmp, std::ios::trunc);
        out << json::serialize(json::object{{"datasets", std::move(datasets)}}) << '\n';
        if (!out && log_) log_("bookmarks: cannot write " + tmp.string());
    }
    fs::rename(tmp, file_, ec);
    if (ec && log_) log_("bookmarks: cannot replace " + file_.string() + ": " + ec.message());
}

} // namespace glyphcast::service
