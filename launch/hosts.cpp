// gleb_hosts: reads a hosts file (which host runs which node of a run, and the bus between the
// hosts; docs/multihost.md), checks it, and prints the plan the multi-host launcher
// (launch/run_scene.sh --hosts) follows, one line per process:
//
//   NODE HOST SSH GLEB BUILD URL
//
// SSH is the ssh destination ("-": this host, no ssh), GLEB the source tree and BUILD the
// build directory on that host, URL the LCM URL the node uses there (udpm ttl=1 out of the
// host's interface; bus.ttl = 0 when every node is on one host). Errors name the file, line, key
// and what is allowed; exit 2.
//
//   gleb_hosts HOSTS.toml --nodes "fem_node dem_node logger_node" [--gleb DIR] [--build DIR]
#include <toml++/toml.h>

#include <CLI/CLI.hpp>
#include <cctype>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Host {
  std::string ssh = "-", iface, gleb, build;
  int line = 0;
};

std::string At(const std::string& file, const toml::node& n) {
  return file + ":" + std::to_string(n.source().begin.line);
}

/// Names, interfaces, ssh destinations and paths end up on a shell's command line: no spaces,
/// quotes or shell metacharacters.
void CheckWord(const std::string& file, const toml::node& n, const std::string& key,
               const std::string& v, const std::string& extra) {
  bool ok = !v.empty();
  for (const char c : v)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || extra.find(c) != std::string::npos))
      ok = false;
  if (!ok)
    throw Error(At(file, n) + ": " + key + " = '" + v + "' is not allowed: letters, digits and " +
                "the characters '" + extra + "' only");
}

std::string Str(const std::string& file, const toml::node& n, const std::string& key) {
  const auto v = n.value<std::string>();
  if (!v) throw Error(At(file, n) + ": " + key + " must be a string");
  return *v;
}

int64_t Int(const std::string& file, const toml::node& n, const std::string& key, int64_t lo,
            int64_t hi) {
  const auto v = n.value<int64_t>();
  if (!v || *v < lo || *v > hi)
    throw Error(At(file, n) + ": " + key + " must be a whole number " + std::to_string(lo) +
                " to " + std::to_string(hi));
  return *v;
}

void Only(const std::string& file, const toml::table& t, const std::string& where,
          const std::set<std::string>& allowed) {
  for (const auto& [k, v] : t)
    if (!allowed.count(std::string(k.str()))) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw Error(At(file, v) + ": unknown key '" + std::string(k.str()) + "' in " + where +
                  " (allowed: " + list + ")");
    }
}

int Main(int argc, char** argv) {
  CLI::App app{"gleb_hosts: checks a hosts file and prints the multi-host launch plan"};
  std::string file, needs, gleb = ".", build = "build";
  app.add_option("hosts", file, "hosts file (TOML, docs/multihost.md)")->required();
  app.add_option("--nodes", needs, "the nodes the scene needs (coordinator --check)")->required();
  app.add_option("--gleb", gleb, "this host's source tree (default for every host)");
  app.add_option("--build", build, "this host's build directory (default for every host)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (const auto& [what, v] : {std::pair{"--gleb", gleb}, std::pair{"--build", build}})
      for (const char c : v)
        if (!(std::isalnum(static_cast<unsigned char>(c)) ||
              std::string("/_.-+").find(c) != std::string::npos))
          throw Error(std::string(what) + " '" + v +
                      "': the path goes onto the hosts' command lines: letters, digits and the "
                      "characters '/_.-+' only");
    toml::table t;
    try {
      t = toml::parse_file(file);
    } catch (const toml::parse_error& e) {
      throw Error(file + ":" + std::to_string(e.source().begin.line) + ": " +
                  std::string(e.description()));
    }
    Only(file, t, "the file", {"bus", "hosts", "nodes"});
    std::string group = "239.255.76.67";
    int64_t port = 7667, rbuf = 8388608, ttl = 1;
    const toml::node* ttl_node = nullptr;
    if (const auto* b = t["bus"].as_table()) {
      Only(file, *b, "[bus]", {"group", "port", "recv_buf_size", "ttl"});
      if (const auto* tl = b->get("ttl")) {
        ttl = Int(file, *tl, "bus.ttl", 0, 1);
        ttl_node = tl;
      }
      if (const auto* g = b->get("group")) {
        group = Str(file, *g, "bus.group");
        unsigned a = 0, x = 0, y = 0, z = 0;
        char tail = 0;
        if (std::sscanf(group.c_str(), "%u.%u.%u.%u%c", &a, &x, &y, &z, &tail) != 4 || a < 224 ||
            a > 239 || x > 255 || y > 255 || z > 255)
          throw Error(At(file, *g) + ": bus.group = '" + group +
                      "' is not an IPv4 multicast address (224.0.0.0 to 239.255.255.255; "
                      "239.x.x.x: administratively scoped, for one site)");
      }
      if (const auto* p = b->get("port")) port = Int(file, *p, "bus.port", 1024, 65535);
      if (const auto* r = b->get("recv_buf_size"))
        rbuf = Int(file, *r, "bus.recv_buf_size", 65536, 1 << 30);
    }
    const auto* hosts = t["hosts"].as_table();
    if (!hosts || hosts->empty())
      throw Error(file + ": no [hosts.NAME] table: name at least one host (docs/multihost.md)");
    std::map<std::string, Host> hs;
    for (const auto& [k, v] : *hosts) {
      const std::string name(k.str());
      CheckWord(file, v, "host name", name, "_.-");
      const auto* h = v.as_table();
      if (!h) throw Error(At(file, v) + ": hosts." + name + " must be a table");
      Only(file, *h, "[hosts." + name + "]", {"ssh", "interface", "gleb", "build"});
      Host x;
      x.line = static_cast<int>(v.source().begin.line);
      if (const auto* s = h->get("ssh")) {
        x.ssh = Str(file, *s, "hosts." + name + ".ssh");
        CheckWord(file, *s, "hosts." + name + ".ssh", x.ssh, "_.-@:");
        if (x.ssh[0] == '-')
          throw Error(At(file, *s) + ": hosts." + name + ".ssh = '" + x.ssh +
                      "' starts with '-' (ssh would read it as an option); leave ssh out for "
                      "this host");
      }
      const auto* i = h->get("interface");
      if (!i)
        throw Error(At(file, v) + ": hosts." + name +
                    ".interface is missing: the interface the run's multicast goes out on "
                    "there (its route must use it, e.g. eth1)");
      x.iface = Str(file, *i, "hosts." + name + ".interface");
      CheckWord(file, *i, "hosts." + name + ".interface", x.iface, "_.-@");
      x.gleb = gleb;
      if (const auto* g = h->get("gleb")) {
        x.gleb = Str(file, *g, "hosts." + name + ".gleb");
        CheckWord(file, *g, "hosts." + name + ".gleb", x.gleb, "/_.-+");
      }
      x.build = x.gleb == gleb ? build : x.gleb + "/build";
      if (const auto* bd = h->get("build")) {
        x.build = Str(file, *bd, "hosts." + name + ".build");
        CheckWord(file, *bd, "hosts." + name + ".build", x.build, "/_.-+");
      }
      hs[name] = x;
    }
    const auto* nodes = t["nodes"].as_table();
    if (!nodes) throw Error(file + ": no [nodes] table: say which host runs each node");
    std::set<std::string> need{"coordinator"};
    std::istringstream in(needs);
    for (std::string n; in >> n;) need.insert(n);
    std::string allowed;
    for (const auto& n : need) allowed += (allowed.empty() ? "" : ", ") + n;
    std::map<std::string, std::string> where;
    for (const auto& [k, v] : *nodes) {
      const std::string n(k.str());
      if (!need.count(n))
        throw Error(At(file, v) + ": nodes." + n + ": this scene runs no such node (it runs " +
                    allowed + ")");
      const std::string h = Str(file, v, "nodes." + n);
      if (!hs.count(h)) {
        std::string names;
        for (const auto& [hn, _] : hs) names += (names.empty() ? "" : ", ") + hn;
        throw Error(At(file, v) + ": nodes." + n + " = '" + h + "': no [hosts." + h +
                    "] (hosts: " + names + ")");
      }
      where[n] = h;
    }
    for (const auto& n : need)
      if (!where.count(n))
        throw Error(file + ": nodes." + n + " is missing: the scene needs " + allowed +
                    ", each on a host");
    // ttl = 0 keeps the traffic on one host: only when every process runs on the same one.
    std::set<std::string> used;
    for (const auto& [n, h] : where) used.insert(h);
    if (ttl == 0 && used.size() > 1)
      throw Error(At(file, *ttl_node) +
                  ": bus.ttl = 0 keeps the traffic on one host, but the nodes run on " +
                  std::to_string(used.size()) + " hosts: use ttl = 1 (one LAN)");
    const std::string opts = "?ttl=" + std::to_string(ttl);
    // The coordinator last: the launcher starts the others, then it.
    for (const auto& n : need) {
      if (n == "coordinator") continue;
      const Host& x = hs[where[n]];
      std::printf("%s %s %s %s %s udpm://%s:%lld%s%s&recv_buf_size=%lld\n", n.c_str(),
                  where[n].c_str(), x.ssh.c_str(), x.gleb.c_str(), x.build.c_str(), group.c_str(),
                  static_cast<long long>(port), opts.c_str(),
                  ttl == 1 ? ("&iface=" + x.iface).c_str() : "", static_cast<long long>(rbuf));
    }
    const Host& c = hs[where["coordinator"]];
    std::printf("coordinator %s %s %s %s udpm://%s:%lld%s%s&recv_buf_size=%lld\n",
                where["coordinator"].c_str(), c.ssh.c_str(), c.gleb.c_str(), c.build.c_str(),
                group.c_str(), static_cast<long long>(port), opts.c_str(),
                ttl == 1 ? ("&iface=" + c.iface).c_str() : "", static_cast<long long>(rbuf));
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "gleb_hosts: %s\n", e.what());
    return 2;
  }
}

}  // namespace

int main(int argc, char** argv) { return Main(argc, argv); }
