# Shared by the bench scripts that time renders: source it.

# The render time metarender reports on stderr: BINARY SCENE OUT.exr [RENDER ARGS…].
render_secs() {
    "$1" render "$2" -o "$3" "${@:4}" 2>&1 | sed -n 's/.*rendered in \([0-9.]*\) s.*/\1/p'
}

# The smaller of two numbers.
min() {
    awk -v x="$1" -v y="$2" 'BEGIN { print (x < y) ? x : y }'
}
