# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.
#
# Ruby Strings of many encodings, each as a line "<Marshal dump in hex> <JSON
# of its text>": the text is what the bridge's rule for names and messages
# must give (roby_log_bridge/plan/text.py), computed by Ruby itself.
require 'json'

def text_of(str)
  enc = str.encoding == Encoding::BINARY ? Encoding::UTF_8 : str.encoding
  str.dup.force_encoding(enc)
     .scrub { |bad| bad.bytes.map { |b| format('\x%02X', b) }.join }
     .encode('UTF-8')
end

strings = [
  'Demo::Task', 'Démo::Tâche', 'Demo::Task'.b, '#<Class:0x00007fa873120c00>::Test'.b,
  "caf\xC3\xA9".b, "caf\xE9".b, "\xE3\x81A".b, "a\xFFb\xFE", "\xE3\x81",
  "caf\xE9".force_encoding('ISO-8859-1'), 'plain'.force_encoding('US-ASCII'),
  "a\xFFb".force_encoding('US-ASCII'), "\x82\xA0".force_encoding('Shift_JIS'),
  "x\x82".force_encoding('Shift_JIS'), "\xA4\xA2".force_encoding('EUC-JP'),
  "\x80 1".force_encoding('Windows-1252'), "\xFF\xFEa\x00".force_encoding('UTF-16LE'),
  'a\\xFF', ''.b
]
strings.each do |s|
  puts "#{Marshal.dump(s).unpack1('H*')} #{JSON.generate(text_of(s))}"
end
puts "#{Marshal.dump(:start).unpack1('H*')} #{JSON.generate('start')}"
