# Source me (bash): activates the ersfd-rig venv and the ros2_ws overlay, and puts bin/ (the
# ersfd-rig command) first on PATH.
#   source scripts/env.sh
# Run scripts/bootstrap.sh first (./ersfd-rig and `make test` do it for you).
# Honours ERSFD_VENV and ERSFD_WS like bootstrap.sh.
_ersfd_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_ersfd_venv="${ERSFD_VENV:-$_ersfd_root/.venv}"
_ersfd_ws="${ERSFD_WS:-$_ersfd_root/ros2_ws}"
if [[ ! -f "$_ersfd_venv/bin/activate" || ! -f "$_ersfd_ws/install/setup.bash" ]]; then
    echo "env.sh: ersfd-rig is not bootstrapped; run: $_ersfd_root/scripts/bootstrap.sh" >&2
    unset _ersfd_root _ersfd_venv _ersfd_ws
    return 1
fi
# A venv made for an apt ROS 2 (system site packages) needs that ROS sourced first.
if grep -q '^include-system-site-packages *= *true' "$_ersfd_venv/pyvenv.cfg" \
        && [[ -z "${ROS_DISTRO:-}" && -f /opt/ros/jazzy/setup.bash ]]; then
    # shellcheck disable=SC1091
    source /opt/ros/jazzy/setup.bash
fi
# shellcheck disable=SC1091
source "$_ersfd_venv/bin/activate"
# shellcheck disable=SC1091
source "$_ersfd_ws/install/setup.bash"
export ERSFD_ROOT="$_ersfd_root"
case ":$PATH:" in
    *":$_ersfd_root/bin:"*) ;;
    *) export PATH="$_ersfd_root/bin:$PATH" ;;
esac
unset _ersfd_root _ersfd_venv _ersfd_ws
