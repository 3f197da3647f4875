# Minimal stand-ins for Tractor's job operators: evaluates a .alf file and prints every command.
proc opts {argv} { if {[llength $argv] % 2} { error "odd option list: $argv" }; return $argv }
proc Job {args} { set o [opts $args]; if {[dict exists $o -subtasks]} { uplevel #0 [dict get $o -subtasks] } }
proc Task {title args} {
  set o [opts $args]; puts "TASK $title"
  if {[dict exists $o -subtasks]} { uplevel #0 [dict get $o -subtasks] }
  if {[dict exists $o -cmds]} { uplevel #0 [dict get $o -cmds] }
}
proc RemoteCmd {launch args} { opts $args; puts "CMD [join $launch \x1f]" }
proc Instance {title} { puts "INSTANCE $title" }
source [lindex $argv 0]
