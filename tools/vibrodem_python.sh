#!/usr/bin/env bash
# Print the path of a Python interpreter that can import numpy, scipy, h5py and matplotlib.
# Tries $VIBRODEM_PYTHON, then /usr/bin/python3, then python3 on PATH; exits 1 if none works.
set -u

modules=(numpy scipy h5py matplotlib)
declare -A debian_package=([numpy]=python3-numpy [scipy]=python3-scipy [h5py]=python3-h5py
                           [matplotlib]=python3-matplotlib)

candidates=()
if [[ -n "${VIBRODEM_PYTHON:-}" ]]; then candidates+=("$VIBRODEM_PYTHON"); fi
candidates+=(/usr/bin/python3)
if on_path=$(command -v python3 2>/dev/null); then candidates+=("$on_path"); fi

report=""
declare -A all_missing=()
tried=()
for py in "${candidates[@]}"; do
  for seen in "${tried[@]+"${tried[@]}"}"; do [[ "$seen" == "$py" ]] && continue 2; done
  tried+=("$py")
  if ! command -v "$py" >/dev/null 2>&1; then
    report+="  $py: not found"$'\n'
    continue
  fi
  missing=()
  for m in "${modules[@]}"; do
    if ! "$py" -c "import $m" >/dev/null 2>&1; then missing+=("$m"); all_missing[$m]=1; fi
  done
  if [[ ${#missing[@]} -eq 0 ]]; then
    if [[ -n "$report" && -n "${VIBRODEM_PYTHON:-}" ]]; then
      echo "vibrodem_python.sh: warning: VIBRODEM_PYTHON unusable, using $py instead:" >&2
      printf '%s' "$report" >&2
    fi
    if [[ "$py" == */* ]]; then echo "$py"; else command -v "$py"; fi
    exit 0
  fi
  report+="  $py: missing ${missing[*]}"$'\n'
done

packages=()
for m in "${modules[@]}"; do [[ -n "${all_missing[$m]:-}" ]] && packages+=("${debian_package[$m]}"); done
{
  echo "vibrodem_python.sh: no Python interpreter can import ${modules[*]}:"
  printf '%s' "$report"
  if [[ ${#packages[@]} -gt 0 ]]; then
    echo "Install them (Debian/Ubuntu): sudo apt-get install ${packages[*]}"
  else
    echo "Install them (Debian/Ubuntu): sudo apt-get install python3 python3-numpy python3-scipy python3-h5py python3-matplotlib"
  fi
  echo "or point VIBRODEM_PYTHON at an interpreter that has them."
} >&2
exit 1
