// hbig farm: a shot on a Slurm cluster (docs/farm.md), and hbig assemble.
//
// `hbig farm submit` writes a job folder next to the output (job.json, two
// sbatch scripts a user can read and edit, logs/, tiles/, tasks/) and
// submits a job array whose task i renders frame chunk i / T in tile i % T
// (T = C x R tiles) as one `hbig render --frames CHUNK --cropwindow TILE
// --skip-existing` process, into tiles/<tile>/; and a job that depends on
// it (afterok, killed when the dependency cannot be met) and runs `hbig
// farm assemble`, which pastes each frame's tiles into the output (one
// tile: moves it there) and removes the tiles. Outputs are atomic all the
// way, so a task killed mid-frame leaves no partial file; `hbig farm
// resubmit` submits again the tasks whose tiles are missing (tasks skip
// what is complete) and the assembly; `hbig farm status` reads the files
// and squeue (sacct too where accounting is on). Slurm does the
// scheduling: hbig only writes scripts and calls sbatch, squeue and sacct.
#include "commands.h"

#include "output/exr_assemble.h"
#include "output/exr_output.h"
#include "render/sequence.h"
#include "util/atomic_file.h"

#include <hbig/error.h>

#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

namespace hbig {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

/// The job folder's format (job.json "format").
constexpr int kJobFormat = 1;

/// s quoted for bash: in single quotes, each ' as '\''.
std::string shell_quote(const std::string& s)
{
    std::string q = "'";
    for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

/// What a command printed on stdout and its exit status.
struct Ran {
    int status = -1;
    std::string out;
};

/// Runs argv (through sh, every word quoted) with stdout captured; stderr
/// passes through, or is dropped when quiet (squeue and sacct's notes).
Ran run_command(const std::vector<std::string>& argv, bool quiet = false)
{
    std::string line;
    for (const std::string& a : argv) line += (line.empty() ? "" : " ") + shell_quote(a);
    if (quiet) line += " 2>/dev/null";
    Ran r;
    FILE* p = ::popen(line.c_str(), "r");
    if (!p) return r;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
    const int st = ::pclose(p);
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
}

/// The absolute path of this program (the tasks run the same build).
std::string self_path()
{
    std::error_code ec;
    const fs::path p = fs::read_symlink("/proc/self/exe", ec);
    if (ec) throw RunError("hbig farm: cannot find this program's path (/proc/self/exe)");
    return p.string();
}

/// The tile grid "CxR".
std::pair<int, int> parse_tiles(const std::string& s)
{
    int c = 0, r = 0;
    char x = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%d%c%d%c", &c, &x, &r, &extra) != 3 || x != 'x' || c < 1 || r < 1 || c > 64 || r > 64)
        throw Error("--tiles " + s + ": expected CxR, 1 to 64 tiles across and down (e.g. 2x2)");
    return {c, r};
}

/// Tile k's --cropwindow of a C x R grid, row-major from the top left:
/// neighbours share their boundary's fraction, so their pixels (rounded up
/// as pbrt rounds, ceil(W x)) neither overlap nor leave a gap.
std::string crop_of(int k, int c, int r)
{
    const int i = k % c, j = k / c;
    char buf[128];
    std::snprintf(buf, sizeof buf, "%.9g,%.9g,%.9g,%.9g", double(i) / c, double(i + 1) / c, double(j) / r, double(j + 1) / r);
    return buf;
}

/// The job folder and what it holds.
struct Job {
    fs::path dir;
    json j;

    std::vector<int> frames() const { return j["frames"].get<std::vector<int>>(); }
    int tiles() const { return j["tiles"][0].get<int>() * j["tiles"][1].get<int>(); }
    int frames_per_task() const { return j["frames_per_task"].get<int>(); }
    int chunks() const { return int((frames().size() + std::size_t(frames_per_task()) - 1) / std::size_t(frames_per_task())); }
    int tasks() const { return chunks() * tiles(); }
    std::string output() const { return j["output"].get<std::string>(); }
    /// Tile k's output pattern.
    std::string tile_output(int k) const { return (dir / "tiles" / std::to_string(k) / fs::path(output()).filename()).string(); }
    /// The frames of chunk c.
    std::vector<int> chunk(int c) const
    {
        const std::vector<int> all = frames();
        const std::size_t n = std::size_t(frames_per_task()), first = std::size_t(c) * n;
        return {all.begin() + std::ptrdiff_t(first), all.begin() + std::ptrdiff_t(std::min(all.size(), first + n))};
    }

    void save() const { write_file_atomically(dir / "job.json", j.dump(2) + "\n"); }

    static Job open(const fs::path& dir)
    {
        Job job;
        job.dir = fs::absolute(dir);
        std::ifstream in(job.dir / "job.json");
        if (!in) throw Error((job.dir / "job.json").string() + ": no farm job here (hbig farm submit writes it)");
        try {
            job.j = json::parse(in);
        } catch (const json::exception& e) {
            throw Error((job.dir / "job.json").string() + ": not a farm job (" + e.what() + ")");
        }
        if (job.j.value("format", 0) != kJobFormat) throw Error((job.dir / "job.json").string() + ": not a job of this hbig's farm format");
        return job;
    }
};

std::string join(const std::vector<int>& v, const char* sep = ",")
{
    std::string s;
    for (const int x : v) s += (s.empty() ? "" : sep) + std::to_string(x);
    return s;
}

/// The sbatch scripts (render.sbatch, assemble.sbatch).
void write_scripts(const Job& job)
{
    const json& j = job.j;
    const std::string stem = j["name"].get<std::string>();
    std::ostringstream head;
    for (const std::string& a : j["sbatch_args"].get<std::vector<std::string>>()) head << "#SBATCH " << a << "\n";
    if (!j["partition"].get<std::string>().empty()) head << "#SBATCH --partition=" << j["partition"].get<std::string>() << "\n";

    std::ostringstream r;
    r << "#!/bin/bash\n"
      << "# hbig farm: " << job.frames().size() << " frames of " << j["scene"].get<std::string>() << " into " << job.output() << ",\n"
      << "# " << job.tasks() << " array tasks: task i renders frame chunk i / TILES, tile i % TILES, as one\n"
      << "# `hbig render --frames CHUNK --skip-existing` process (docs/farm.md).\n"
      << "#SBATCH --job-name=hbig-" << stem << "\n"
      << "#SBATCH --output=" << (job.dir / "logs" / "render_%A_%a.log").string() << "\n"
      << "#SBATCH --cpus-per-task=" << j["cpus_per_task"].get<int>() << "\n"
      << head.str() << "set -u\n"
      << "HBIG=" << shell_quote(j["hbig"].get<std::string>()) << "\n"
      << "JOBDIR=" << shell_quote(job.dir.string()) << "\n"
      << "TILES=" << job.tiles() << "\n"
      << "CHUNKS=(";
    for (int c = 0; c < job.chunks(); ++c) r << (c ? " " : "") << shell_quote(join(job.chunk(c)));
    r << ")\nCROPS=(";
    const int cols = j["tiles"][0].get<int>(), rows = j["tiles"][1].get<int>();
    for (int k = 0; k < job.tiles(); ++k) r << (k ? " " : "") << shell_quote(job.tiles() > 1 ? crop_of(k, cols, rows) : "");
    r << ")\nOUTPUTS=(";
    for (int k = 0; k < job.tiles(); ++k) r << (k ? " " : "") << shell_quote(job.tile_output(k));
    r << ")\nARGS=(";
    const std::vector<std::string> args = j["render_args"].get<std::vector<std::string>>();
    for (std::size_t a = 0; a < args.size(); ++a) r << (a ? " " : "") << shell_quote(args[a]);
    r << ")\n"
      << "i=${SLURM_ARRAY_TASK_ID:?run as a Slurm array task}\n"
      << "chunk=${CHUNKS[$((i / TILES))]}\n"
      << "tile=$((i % TILES))\n"
      << "crop=()\n"
      << "[ -n \"${CROPS[$tile]}\" ] && crop=(--cropwindow \"${CROPS[$tile]}\")\n"
      << "threads=()\n"
      << "case \" ${ARGS[*]} \" in *\" --threads \"*) ;; *) threads=(--threads \"${SLURM_CPUS_PER_TASK:-1}\") ;; esac\n"
      << "echo \"hbig farm: task $i (job ${SLURM_ARRAY_JOB_ID:-?}) on $(hostname): frames $chunk, tile $tile of $TILES; started $(date +%s.%N)\"\n"
      << "\"$HBIG\" render " << shell_quote(j["scene"].get<std::string>())
      << " -o \"${OUTPUTS[$tile]}\" --frames \"$chunk\" --skip-existing \"${threads[@]}\" \"${crop[@]}\" \"${ARGS[@]}\"\n"
      << "rc=$?\n"
      << "echo \"hbig farm: task $i ended $(date +%s.%N) with exit status $rc\"\n"
      << "mkdir -p \"$JOBDIR/tasks\" && echo $rc > \"$JOBDIR/tasks/${SLURM_ARRAY_JOB_ID:-0}.$i.rc\"\n"
      << "exit $rc\n";
    write_file_atomically(job.dir / "render.sbatch", r.str());

    std::ostringstream a;
    a << "#!/bin/bash\n"
      << "# hbig farm: assembles each frame's tiles into " << job.output() << " once every render task\n"
      << "# succeeded (submitted with --dependency=afterok on the render array).\n"
      << "#SBATCH --job-name=hbig-" << stem << "-assemble\n"
      << "#SBATCH --output=" << (job.dir / "logs" / "assemble_%j.log").string() << "\n"
      << "#SBATCH --cpus-per-task=1\n"
      << head.str() << "exec " << shell_quote(j["hbig"].get<std::string>()) << " farm assemble " << shell_quote(job.dir.string()) << "\n";
    write_file_atomically(job.dir / "assemble.sbatch", a.str());
}

/// sbatch's job id ("--parsable": "ID" or "ID;cluster").
std::string sbatch(const std::vector<std::string>& args)
{
    std::vector<std::string> argv{"sbatch", "--parsable"};
    argv.insert(argv.end(), args.begin(), args.end());
    const Ran r = run_command(argv);
    if (r.status != 0) throw RunError("hbig farm: sbatch failed (exit " + std::to_string(r.status) + "); is Slurm reachable (SLURM_CONF)?");
    std::string id = r.out.substr(0, r.out.find_first_of(";\n"));
    if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
        throw RunError("hbig farm: sbatch printed no job id (" + r.out + ")");
    return id;
}

/// Submits the render tasks (all when empty) and the assembly after them;
/// records the submission in job.json and prints the ids.
void submit(Job& job, const std::vector<int>& tasks)
{
    json s;
    s["time"] = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
    std::vector<std::string> assemble_args;
    if (!tasks.empty()) {
        std::string list;
        for (const int t : tasks) list += (list.empty() ? "" : ",") + std::to_string(t);
        const std::string id = sbatch({"--array=" + list, (job.dir / "render.sbatch").string()});
        s["render_job"] = id;
        s["tasks"] = tasks;
        assemble_args = {"--dependency=afterok:" + id, "--kill-on-invalid-dep=yes"};
        std::cout << "hbig farm: submitted render job " << id << " (" << tasks.size() << " array tasks)\n";
    }
    assemble_args.push_back((job.dir / "assemble.sbatch").string());
    s["assemble_job"] = sbatch(assemble_args);
    std::cout << "hbig farm: submitted assemble job " << s["assemble_job"].get<std::string>() << (tasks.empty() ? "" : " (after it)")
              << "\nhbig farm: job folder " << job.dir.string() << "\n";
    job.j["submissions"].push_back(s);
    job.save();
}

/// Where the shot stands, from the files.
struct Progress {
    std::vector<int> done, missing;    ///< frames whose output is (is not) complete
    std::vector<int> tasks_to_run;     ///< tasks with a tile still to render
    std::vector<int> frames_to_assemble;  ///< frames not done whose tiles are all complete
};

Progress progress_of(const Job& job)
{
    Progress p;
    const int tiles = job.tiles();
    std::map<int, int> tiles_done;  // frame -> complete tiles
    for (int c = 0; c < job.chunks(); ++c) {
        const std::vector<int> chunk = job.chunk(c);
        std::vector<bool> frame_done(chunk.size());
        for (std::size_t i = 0; i < chunk.size(); ++i) frame_done[i] = complete_exr_frame(frame_path(job.output(), chunk[i]), chunk[i]);
        for (int k = 0; k < tiles; ++k) {
            bool needed = false;
            for (std::size_t i = 0; i < chunk.size(); ++i) {
                if (frame_done[i]) continue;
                if (complete_exr_frame(frame_path(job.tile_output(k), chunk[i]), chunk[i])) ++tiles_done[chunk[i]];
                else needed = true;
            }
            if (needed) p.tasks_to_run.push_back(c * tiles + k);
        }
        for (std::size_t i = 0; i < chunk.size(); ++i) {
            (frame_done[i] ? p.done : p.missing).push_back(chunk[i]);
            if (!frame_done[i] && tiles_done[chunk[i]] == tiles) p.frames_to_assemble.push_back(chunk[i]);
        }
    }
    return p;
}

/// The job's array tasks and jobs squeue still lists, with their states
/// ("123_4" -> "RUNNING"). Only the last submission's can be queued
/// (resubmit waits for the others); each id is asked alone, as squeue
/// refuses a list with one id it has forgotten (MinJobAge).
std::map<std::string, std::string> queued(const Job& job)
{
    std::map<std::string, std::string> q;
    if (job.j["submissions"].empty()) return q;
    const json& last = job.j["submissions"].back();
    std::vector<std::string> ids{last["assemble_job"].get<std::string>()};
    if (last.contains("render_job")) ids.push_back(last["render_job"].get<std::string>());
    for (const std::string& id : ids) {
        const Ran r = run_command({"squeue", "-h", "-r", "-j", id, "-o", "%i %T"}, true);
        if (r.status != 0) continue;  // an id squeue no longer knows: not queued
        std::istringstream in(r.out);
        std::string task, state;
        while (in >> task >> state) q[task] = state;
    }
    return q;
}

/// The last lines of a task's log that say what went wrong (hbig's own messages).
std::string log_excerpt(const fs::path& log)
{
    std::ifstream in(log);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);)
        if (l.find("error") != std::string::npos || l.find("hbig") == 0 || l.find("slurmstepd") != std::string::npos) lines.push_back(l);
    std::string s;
    for (std::size_t i = lines.size() > 4 ? lines.size() - 4 : 0; i < lines.size(); ++i) s += "    " + lines[i] + "\n";
    return s;
}

/// The exit statuses tasks recorded: task -> (status, its log), the latest submission's last.
std::map<int, std::pair<int, fs::path>> recorded(const Job& job)
{
    std::map<int, std::pair<int, fs::path>> rc;
    for (const json& s : job.j["submissions"]) {
        if (!s.contains("render_job")) continue;
        const std::string id = s["render_job"].get<std::string>();
        for (const int t : s["tasks"].get<std::vector<int>>()) {
            std::ifstream in(job.dir / "tasks" / (id + "." + std::to_string(t) + ".rc"));
            int status = 0;
            if (in >> status) rc[t] = {status, job.dir / "logs" / ("render_" + id + "_" + std::to_string(t) + ".log")};
        }
    }
    return rc;
}

/// Waits until none of the job's Slurm jobs is queued; then 0 when every
/// frame is complete, the failed tasks' status (2 when one refused its
/// input) or 1 otherwise, with what went wrong.
int wait_for(const Job& job)
{
    // Polled gently: every half second at first, every 10 s once the shot runs long.
    for (auto pause = std::chrono::milliseconds(500); !queued(job).empty(); pause = std::min(pause * 5 / 4, std::chrono::milliseconds(10000)))
        std::this_thread::sleep_for(pause);
    const Progress p = progress_of(job);
    if (p.missing.empty()) {
        std::cout << "hbig farm: all " << p.done.size() << " frames written\n";
        return 0;
    }
    int status = kExitFailure;
    const json& last = job.j["submissions"].back();
    std::cerr << "hbig farm: " << p.missing.size() << " of " << job.frames().size() << " frames not written (" << join(p.missing, ", ")
              << ")\n";
    // The first failed task's own message; the others counted.
    std::size_t more = 0;
    bool shown = false;
    for (const auto& [task, r] : recorded(job)) {
        if (r.first == 0 || !last.contains("render_job")) continue;
        if (r.first == kExitInput) status = kExitInput;
        if (shown) {
            ++more;
            continue;
        }
        shown = true;
        std::cerr << "hbig farm: task " << task << " exited " << r.first << " (" << r.second.string() << "):\n" << log_excerpt(r.second);
    }
    if (more) std::cerr << "hbig farm: " << more << " more tasks failed (logs in " << (job.dir / "logs").string() << ")\n";
    std::cerr << "hbig farm: `hbig farm status " << job.dir.string() << "` for details; `hbig farm resubmit` renders what is missing\n";
    return status;
}

struct SubmitOptions {
    std::string scene, output, frames = "0", tiles = "1x1", partition, job_dir;
    int frames_per_task = 1, cpus_per_task = 1;
    std::vector<std::string> sbatch_args;
    bool wait = false;
};

/// The render options the farm sets itself: refused among the passed ones.
void refuse_owned(const std::vector<std::string>& args)
{
    for (const std::string& a : args) {
        const std::string name = a.substr(0, a.find('='));
        for (const char* owned : {"--frames", "--cropwindow", "--pixelbounds", "--skip-existing", "--stats", "-o", "--output"})
            if (name == owned)
                throw Error(std::string("hbig farm submit: ") + owned +
                            " is the farm's own (frames: --frames; tiles: --tiles; each task skips complete frames; logs under the job folder)");
    }
}

int run_submit(const SubmitOptions& o, const std::vector<std::string>& render_args)
{
    refuse_owned(render_args);
    const std::vector<int> frames = parse_frames(o.frames);
    const auto [cols, rows] = parse_tiles(o.tiles);
    if (o.frames_per_task < 1) throw Error("--frames-per-task: expected at least 1");
    if (o.cpus_per_task < 1) throw Error("--cpus-per-task: expected at least 1");
    const fs::path output = fs::absolute(o.output);
    // What every task will run, checked now: the render's own refusals before anything is queued.
    std::vector<std::string> check{o.scene, "-o", output.string(), "--frames", o.frames};
    check.insert(check.end(), render_args.begin(), render_args.end());
    check_render_arguments(check);
    if (frames.size() > 1 && !has_frame_field(output.string()))
        throw Error("-o " + o.output + ": a shot needs a run of # in the output name for the frame number (e.g. shot.####.exr)");
    std::string stem = output.filename().string();
    stem = stem.substr(0, stem.find('#'));
    while (!stem.empty() && (stem.back() == '.' || stem.back() == '_')) stem.pop_back();
    if (stem.empty()) stem = "shot";
    Job job;
    job.dir = o.job_dir.empty() ? output.parent_path() / (stem + ".farm") : fs::absolute(o.job_dir);
    std::error_code ec;
    if (fs::exists(job.dir / "job.json", ec))
        throw Error(job.dir.string() + ": holds a farm job already (hbig farm resubmit " + job.dir.string() + ", or remove it)");
    fs::create_directories(job.dir / "logs", ec);
    if (!ec) fs::create_directories(job.dir / "tasks", ec);
    if (!ec) fs::create_directories(output.parent_path(), ec);
    if (ec) throw OutputError(job.dir.string() + ": cannot create the job folder (" + ec.message() + ")");
    job.j = {{"format", kJobFormat},
             {"name", stem},
             {"scene", fs::absolute(o.scene).string()},
             {"output", output.string()},
             {"frames", frames},
             {"tiles", {cols, rows}},
             {"frames_per_task", o.frames_per_task},
             {"cpus_per_task", o.cpus_per_task},
             {"render_args", render_args},
             {"partition", o.partition},
             {"sbatch_args", o.sbatch_args},
             {"hbig", self_path()},
             {"submissions", json::array()}};
    for (int k = 0; k < job.tiles(); ++k) fs::create_directories(fs::path(job.tile_output(k)).parent_path(), ec);
    write_scripts(job);
    job.save();
    std::vector<int> all(std::size_t(job.tasks()));
    for (int t = 0; t < job.tasks(); ++t) all[std::size_t(t)] = t;
    submit(job, all);
    return o.wait ? wait_for(job) : 0;
}

int run_resubmit(const std::string& dir, bool wait)
{
    Job job = Job::open(dir);
    if (const auto q = queued(job); !q.empty())
        throw Error(job.dir.string() + ": " + std::to_string(q.size()) + " of its Slurm jobs or tasks are still queued or running (" +
                    q.begin()->first + " " + q.begin()->second + "...): wait for them or scancel them first");
    const Progress p = progress_of(job);
    if (p.missing.empty()) {
        std::cout << "hbig farm: all " << p.done.size() << " frames are written; nothing to resubmit\n";
        return 0;
    }
    std::cout << "hbig farm: " << p.missing.size() << " frames not written; " << p.tasks_to_run.size() << " of " << job.tasks()
              << " tasks to run again\n";
    submit(job, p.tasks_to_run);
    return wait ? wait_for(job) : 0;
}

int run_status(const std::string& dir, bool as_json)
{
    const Job job = Job::open(dir);
    const Progress p = progress_of(job);
    const std::map<std::string, std::string> q = queued(job);
    const auto rc = recorded(job);
    const json& last = job.j["submissions"].empty() ? json() : job.j["submissions"].back();
    std::vector<int> running, pending, failed, lost, succeeded;
    if (last.contains("render_job")) {
        const std::string id = last["render_job"].get<std::string>();
        for (const int t : last["tasks"].get<std::vector<int>>()) {
            const auto it = q.find(id + "_" + std::to_string(t));
            const auto r = rc.find(t);
            if (it != q.end()) (it->second == "RUNNING" || it->second == "COMPLETING" ? running : pending).push_back(t);
            else if (r != rc.end()) (r->second.first == 0 ? succeeded : failed).push_back(t);
            else lost.push_back(t);
        }
        // A pending array's tasks squeue lists as one "ID_[a-b]" row.
        for (const auto& [k, state] : q)
            if (k.rfind(id + "_[", 0) == 0) {
                for (const int t : last["tasks"].get<std::vector<int>>())
                    if (std::find(lost.begin(), lost.end(), t) != lost.end()) pending.push_back(t);
                lost.clear();
            }
    }
    // Slurm's own word on the tasks, where accounting is kept (sacct).
    std::map<std::string, std::string> accounted;
    if (last.contains("render_job")) {
        const Ran r = run_command({"sacct", "-n", "-P", "-X", "-j", last["render_job"].get<std::string>(), "-o", "JobID,State"}, true);
        std::istringstream in(r.status == 0 ? r.out : std::string());
        for (std::string l; std::getline(in, l);)
            if (const auto bar = l.find('|'); bar != std::string::npos) accounted[l.substr(0, bar)] = l.substr(bar + 1);
    }
    const bool assembling = !last.is_null() && q.count(last["assemble_job"].get<std::string>());
    if (as_json) {
        json j{{"job_dir", job.dir.string()},
               {"frames", job.frames().size()},
               {"done", p.done},
               {"missing", p.missing},
               {"tasks", job.tasks()},
               {"running", running},
               {"pending", pending},
               {"succeeded", succeeded},
               {"failed", failed},
               {"lost", lost},
               {"to_resubmit", p.tasks_to_run},
               {"assembling", assembling},
               {"sacct", accounted}};
        std::cout << j.dump(2) << "\n";
        return 0;
    }
    std::cout << "hbig farm: " << job.dir.string() << "\n"
              << "  frames: " << p.done.size() << " of " << job.frames().size() << " written"
              << (p.missing.empty() ? std::string() : ", missing " + join(p.missing, ", ")) << "\n"
              << "  tasks of the last submission: " << running.size() << " running, " << pending.size() << " pending, " << succeeded.size()
              << " done, " << failed.size() << " failed, " << lost.size() << " lost (gone without an exit status: killed)\n";
    for (const int t : failed)
        std::cout << "  task " << t << " exited " << rc.at(t).first << ": " << rc.at(t).second.string() << "\n" << log_excerpt(rc.at(t).second);
    for (const auto& [id, state] : accounted) std::cout << "  sacct: " << id << " " << state << "\n";
    if (assembling) std::cout << "  assembly: queued or running\n";
    if (!p.missing.empty() && q.empty()) std::cout << "  hbig farm resubmit " << job.dir.string() << " renders the " << p.tasks_to_run.size() << " tasks left\n";
    return 0;
}

/// The assembly job: every frame whose tiles are complete into its output.
int run_assemble_job(const std::string& dir)
{
    const Job job = Job::open(dir);
    const Progress p = progress_of(job);
    for (const int f : p.frames_to_assemble) {
        const std::string out = frame_path(job.output(), f);
        if (job.tiles() == 1) {
            // One tile is the frame: moved into place whole (the same file system, next to the output).
            std::error_code ec;
            fs::rename(frame_path(job.tile_output(0), f), out, ec);
            if (ec) {  // another file system: copied through an atomic output
                AtomicOutput o(out);
                fs::copy_file(frame_path(job.tile_output(0), f), o.temp_path(), fs::copy_options::overwrite_existing);
                o.commit();
            }
        } else {
            std::vector<std::string> tiles;
            for (int k = 0; k < job.tiles(); ++k) tiles.push_back(frame_path(job.tile_output(k), f));
            assemble_tiles(tiles, out);
            for (const std::string& t : tiles) fs::remove(t);
        }
        std::cout << "hbig farm: frame " << f << " -> " << out << "\n";
    }
    const Progress after = progress_of(job);
    if (!after.missing.empty()) {
        std::cerr << "hbig farm: " << after.missing.size() << " frames still miss tiles (" << join(after.missing, ", ") << ")\n";
        return kExitFailure;
    }
    // Done: the tiles' folders (and what killed tasks left in them) go.
    std::error_code ec;
    fs::remove_all(job.dir / "tiles", ec);
    std::cout << "hbig farm: all " << after.done.size() << " frames written\n";
    return 0;
}

}  // namespace

void add_assemble_command(CLI::App& app, int& status)
{
    auto tiles = std::make_shared<std::vector<std::string>>();
    auto output = std::make_shared<std::string>();
    CLI::App* a = app.add_subcommand(
        "assemble", "Paste the tiles of one render (EXRs of --cropwindow or --pixelbounds crops) into the whole frame");
    a->add_option("tiles", *tiles, "Tile EXRs of one render: same scene, options, seed and display window, covering it once")->required();
    a->add_option("-o,--output", *output, "The frame's EXR")->required();
    a->callback([tiles, output, &status] {
        const AssembleReport r = assemble_tiles(*tiles, *output);
        std::cout << "hbig assemble: " << r.tiles << " tiles -> " << *output << " (" << r.width << "x" << r.height << ")\n";
        status = 0;
    });
}

void add_farm_command(CLI::App& app, int& status)
{
    CLI::App* farm = app.add_subcommand("farm", "Render a shot on a Slurm cluster: frames and tiles as array tasks (docs/farm.md)");
    farm->require_subcommand(1);

    auto o = std::make_shared<SubmitOptions>();
    CLI::App* s = farm->add_subcommand("submit",
                                       "Write the job folder and sbatch scripts next to the output and submit the render array and its "
                                       "assembly; other options are hbig render's, passed to every task");
    s->allow_extras();
    s->add_option("scene", o->scene, "Scene file (on a file system every node sees)")->required();
    s->add_option("-o,--output", o->output, "Output pattern, shot.####.exr (# runs: the zero-padded frame)")->required();
    s->add_option("--frames", o->frames, "Frames as render managers write them (12, 1-240, 1-240x2, comma lists)")->capture_default_str();
    s->add_option("--tiles", o->tiles, "Tiles per frame, CxR (each its own task, assembled bit for bit)")->capture_default_str();
    s->add_option("--frames-per-task", o->frames_per_task, "Frames a task renders in one process (scene loaded once)")
        ->capture_default_str();
    s->add_option("--cpus-per-task", o->cpus_per_task, "Cores Slurm gives each task (its render threads, unless --threads is given)")
        ->capture_default_str();
    s->add_option("--partition", o->partition, "Slurm partition");
    s->add_option("--sbatch-arg", o->sbatch_args, "A line for the scripts' #SBATCH header, e.g. --time=2:00:00 (repeatable)");
    s->add_option("--job-dir", o->job_dir, "The job folder (default: next to the output, NAME.farm)");
    s->add_flag("--wait", o->wait, "Return when the shot is done: exit 0 only if every frame was written");
    s->callback([o, s, &status] { status = run_submit(*o, s->remaining()); });

    auto dir = std::make_shared<std::string>();
    auto wait = std::make_shared<bool>(false);
    auto as_json = std::make_shared<bool>(false);
    CLI::App* st = farm->add_subcommand("status", "Frames written, tasks running, pending, failed or lost, from the files and squeue");
    st->add_option("job_dir", *dir, "The job folder")->required();
    st->add_flag("--json", *as_json, "As JSON");
    st->callback([dir, as_json, &status] { status = run_status(*dir, *as_json); });

    CLI::App* re = farm->add_subcommand("resubmit", "Submit again only the tasks whose frames are not written, and the assembly");
    re->add_option("job_dir", *dir, "The job folder")->required();
    re->add_flag("--wait", *wait, "Return when the shot is done: exit 0 only if every frame was written");
    re->callback([dir, wait, &status] { status = run_resubmit(*dir, *wait); });

    CLI::App* as = farm->add_subcommand("assemble", "The assembly job's work: every frame whose tiles are complete into its output");
    as->add_option("job_dir", *dir, "The job folder")->required();
    as->callback([dir, &status] { status = run_assemble_job(*dir); });
}

}  // namespace hbig
