#!/bin/sh
# build-lcm-jar.sh JAVAC JAR LCM_JAR OUT_JAR CLASSES_DIR JAVA_DIR... : compiles every generated
# .java under the JAVA_DIRs against lcm.jar and packs the classes into OUT_JAR.
set -eu
javac=$1 jar=$2 lcmjar=$3 out=$4 classes=$5
shift 5
rm -rf "$classes"
mkdir -p "$classes"
find "$@" -name '*.java' >"$classes.list"
"$javac" -nowarn -cp "$lcmjar" -d "$classes" @"$classes.list"
"$jar" cf "$out" -C "$classes" .
