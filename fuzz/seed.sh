#!/usr/bin/env bash
# Seeds the corpus of every fuzz target from the shared meshes (../../shared/meshes, the
# folder beside the repository) plus a few tiny hand-written files per format. The corpus goes
# to fuzz/corpus/TARGET/, which is ignored by git: the shared meshes are never copied into the
# repository. Usage: bash fuzz/seed.sh [MESHES_DIR]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
meshes=${1:-../../shared/meshes}
[[ -d $meshes ]] || { echo "seed.sh: $meshes not found" >&2; exit 1; }

# Files larger than this are cut to their first bytes: libFuzzer's default -max_len is small
# anyway, and a headers-plus-first-records prefix is what the readers' branches depend on.
max=65536

# add TARGET NAME FILE [SELECTOR]: copies the first $max bytes of FILE into TARGET's corpus as
# NAME, with one selector byte in front when given (targets gz and clean read the format from
# their first byte: 0 obj, 1 off, 2 ply, 3 stl).
add() {
    local dir="corpus/$1" name=$2 file=$3 selector=${4:-}
    mkdir -p "$dir"
    {
        [[ -n $selector ]] && printf "\\x$selector"
        head -c "$max" "$file"
    } > "$dir/$name"
}

tiny=$(mktemp -d)
trap 'rm -rf "$tiny"' EXIT
printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nf 1/1 2/2 3/3\nf 1 3 4\n' > "$tiny/quad.obj"
printf 'OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n' > "$tiny/quad.off"
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' > "$tiny/tri.ply"
printf 'solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n' > "$tiny/tri.stl"

for file in "$meshes"/* "$tiny"/*; do
    name=$(basename "$file")
    lower=$(echo "$name" | tr 'A-Z' 'a-z')
    plain=${lower%.gz}
    case $plain in
        *.obj) target=obj; selector=00 ;;
        *.off) target=off; selector=01 ;;
        *.ply) target=ply; selector=02 ;;
        *.stl) target=stl; selector=03 ;;
        *) continue ;;
    esac
    # Every file seeds the gz target as stored (compressed or not) and, as the decompressed
    # text behind the selector byte, the clean target; the reader targets get the plain bytes.
    add gz "$name" "$file" "$selector"
    if [[ $lower == *.gz ]]; then
        gzip -dc "$file" > "$tiny/$plain"
        file="$tiny/$plain"
    fi
    add "$target" "$plain" "$file"
    [[ $target == obj ]] && add obj_uv "$plain" "$file"
    add clean "$plain" "$file" "$selector"
done
for target in corpus/*; do
    echo "seed.sh: $target: $(ls "$target" | wc -l) files"
done
