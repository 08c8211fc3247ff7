# Sourced by the install scripts: hold the project's install lock for the rest of the
# script, so that installs and the checks of what is installed run one at a time (.ci/run
# starts an install in the background while cargo compiles; a test that needs the
# package meanwhile waits here, and then finds it installed and configured). A script
# started under the lock (HYDEM_APT_LOCKED=1) does not take it again.
if [ "${HYDEM_APT_LOCKED:-}" != 1 ] && command -v flock >/dev/null 2>&1; then
    exec 9>"${TMPDIR:-/tmp}/hydem-apt-install.lock"
    flock 9
    export HYDEM_APT_LOCKED=1
fi
