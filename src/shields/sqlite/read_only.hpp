#pragma once
// Opening an SQLite database (a sweep's catalog) for reading only, writing nothing to it or
// beside it (README "Failure behaviour"): `shields catalog` and `shields analyze` read catalogs
// this way, so both work on read-only media.

#include <sqlite3.h>

#include <filesystem>
#include <string>

namespace shields::sqlite {

// The URI `file:PATH?OPTIONS` (https://sqlite.org/uri.html: '%', '?' and '#' escaped).
std::string uri(const std::filesystem::path& file, const std::string& options);

struct ReadOnly {
  sqlite3* db = nullptr;  // nullptr where the file could not be opened at all
  int rc = SQLITE_OK;     // SQLITE_OK when db answers a query
  std::string message;    // SQLite's message where rc is not SQLITE_OK
};

// Opens `file` as `mode=ro`, and where that cannot be read (a read-only medium, on which the WAL's
// shared memory file cannot be made) as `mode=ro&immutable=1`. The caller owns `db` (also when
// rc is not SQLITE_OK) and closes it.
ReadOnly open_read_only(const std::filesystem::path& file);

}  // namespace shields::sqlite
