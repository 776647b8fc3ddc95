// The simulated labeller's vocabulary: how a VLM might name each catalogue
// category (scenes/data/catalogue/grocery.json ids and display names), a
// generic word for its products, and packaging words.
#include <algorithm>
#include <cctype>
#include <map>

#include "simulated_sensors_internal.h"

namespace gist::generators::internal {
namespace {

struct Entry {
  // First: the catalogue's display name; then synonyms a model uses.
  std::vector<std::string> spellings;
  std::vector<std::string> generic_words;
};

const std::map<std::string, Entry, std::less<>>& Table() {
  static const auto* table = new std::map<std::string, Entry, std::less<>>{
      {"lentils",
       {{"Lentils & dals", "Lentils & Pulses", "dal", "Pulses", "Lentils"},
        {"Dal", "Lentils"}}},
      {"beans",
       {{"Beans & whole pulses", "Beans", "Pulses", "Dried beans", "Legumes"},
        {"Beans", "Chana"}}},
      {"ground_spices",
       {{"Ground spices",
         "Spices",
         "masala",
         "Spice powders",
         "Powdered spices"},
        {"Powder", "Spice"}}},
      {"whole_spices",
       {{"Whole spices & seeds",
         "Spices",
         "Whole spices",
         "Seeds",
         "Spices & seeds"},
        {"Seeds", "Spice"}}},
      {"spice_mixes",
       {{"Masala mixes", "Spice Blends", "masala", "Spices", "Spice mixes"},
        {"Masala", "Spice Mix"}}},
      {"salt", {{"Salt", "Salts", "Seasoning", "Spices"}, {"Salt"}}},
      {"rice", {{"Rice", "Rice & grains", "Basmati", "Grains"}, {"Rice"}}},
      {"flours",
       {{"Atta & flours", "Flour", "Atta", "Flours & atta", "Baking & flours"},
        {"Atta", "Flour"}}},
      {"grains",
       {{"Poha, sooji & millets",
         "Grains",
         "Millets",
         "Rava & poha",
         "Cereals"},
        {"Poha", "Rava"}}},
      {"sugar_jaggery",
       {{"Sugar & jaggery", "Sugar", "Sweeteners", "Jaggery", "Gur & sugar"},
        {"Sugar"}}},
      {"namkeen",
       {{"Namkeen", "Snacks", "Savoury snacks", "Indian snacks", "Bhujia"},
        {"Namkeen", "Mix"}}},
      {"chips",
       {{"Chips & crisps", "Chips", "Crisps", "Snacks", "Potato chips"},
        {"Chips"}}},
      {"papad",
       {{"Papad & appalam", "Papad", "Papadums", "Pappadam", "Snacks"},
        {"Papad"}}},
      {"dry_fruits_nuts",
       {{"Dry fruits & nuts",
         "Nuts",
         "Dried fruit",
         "Dry fruits",
         "Nuts & seeds"},
        {"Nuts", "Dry Fruit"}}},
      {"sweets",
       {{"Mithai & sweets", "Sweets", "Mithai", "Indian sweets", "Desserts"},
        {"Sweets", "Mithai"}}},
      {"biscuits",
       {{"Biscuits & cookies", "Biscuits", "Cookies", "Snacks", "Crackers"},
        {"Biscuits", "Cookies"}}},
      {"rusks_cakes",
       {{"Rusks, toast & cakes", "Rusk", "Bakery", "Toast", "Cakes"},
        {"Rusk", "Toast"}}},
      {"pickles",
       {{"Pickles", "Achar", "Pickle", "Pickles & chutneys", "Condiments"},
        {"Pickle", "Achar"}}},
      {"chutneys",
       {{"Chutneys", "Chutney", "Condiments", "Pickles & chutneys", "Dips"},
        {"Chutney"}}},
      {"cooking_sauces",
       {{"Cooking & table sauces",
         "Sauces",
         "Condiments",
         "Ketchup & sauces",
         "Table sauces"},
        {"Sauce"}}},
      {"cooking_pastes",
       {{"Cooking pastes",
         "Pastes",
         "Cooking paste",
         "Sauces & pastes",
         "Ginger garlic paste"},
        {"Paste"}}},
      {"ready_meals",
       {{"Ready meals & kits",
         "Ready to eat",
         "Ready meals",
         "Instant meals",
         "Meal kits"},
        {"Ready Meal", "Curry"}}},
      {"instant_mixes",
       {{"Instant mixes",
         "Instant mix",
         "Batter mixes",
         "Ready mixes",
         "Breakfast mixes"},
        {"Mix", "Instant Mix"}}},
      {"frozen_breads",
       {{"Frozen breads & parathas",
         "Frozen",
         "Frozen paratha",
         "Frozen breads",
         "Parathas"},
        {"Paratha", "Roti"}}},
      {"frozen_snacks",
       {{"Frozen snacks",
         "Frozen",
         "Frozen food",
         "Frozen appetizers",
         "Samosas"},
        {"Samosa", "Snack"}}},
      {"frozen_vegetables",
       {{"Frozen vegetables",
         "Frozen veg",
         "Frozen",
         "Frozen veggies",
         "Vegetables"},
        {"Vegetables"}}},
      {"frozen_desserts",
       {{"Kulfi & ice cream",
         "Ice cream",
         "Frozen desserts",
         "Kulfi",
         "Frozen"},
        {"Kulfi", "Ice Cream"}}},
      {"yogurt",
       {{"Dahi, lassi & yogurt", "Yogurt", "Dairy", "Curd", "Yoghurt & lassi"},
        {"Dahi", "Yogurt"}}},
      {"paneer",
       {{"Paneer & khoya", "Paneer", "Dairy", "Cheese", "Cottage cheese"},
        {"Paneer"}}},
      {"butter_cheese",
       {{"Butter, cheese & milk",
         "Dairy",
         "Butter & cheese",
         "Cheese",
         "Milk products"},
        {"Butter", "Cheese"}}},
      {"vegetables",
       {{"Fresh vegetables",
         "Vegetables",
         "Produce",
         "Veggies",
         "Fresh produce"},
        {"Vegetable"}}},
      {"fruits",
       {{"Fresh fruits", "Fruit", "Produce", "Fruits", "Fresh produce"},
        {"Fruit"}}},
      {"herbs",
       {{"Fresh herbs & leaves", "Herbs", "Produce", "Fresh herbs", "Greens"},
        {"Herbs", "Leaves"}}},
      {"tea",
       {{"Tea", "Chai", "Tea & beverages", "Teas", "Beverages"},
        {"Tea", "Chai"}}},
      {"coffee",
       {{"Coffee",
         "Coffee & tea",
         "Beverages",
         "Filter coffee",
         "Instant coffee"},
        {"Coffee"}}},
      {"drinks",
       {{"Juices & drinks", "Beverages", "Juice", "Drinks", "Soft drinks"},
        {"Juice", "Drink"}}},
      {"health_drinks",
       {{"Health drinks & tonics",
         "Health drinks",
         "Beverages",
         "Malt drinks",
         "Nutrition drinks"},
        {"Health Drink", "Drink Mix"}}},
      {"ghee",
       {{"Ghee & vanaspati",
         "Ghee",
         "Oils & ghee",
         "Clarified butter",
         "Cooking fats"},
        {"Ghee"}}},
      {"cooking_oils",
       {{"Cooking oils", "Oil", "Oils & ghee", "Edible oils", "Oils"},
        {"Oil"}}},
      {"instant_noodles",
       {{"Instant noodles",
         "Noodles",
         "Ramen",
         "Noodles & pasta",
         "Instant food"},
        {"Noodles"}}},
      {"vermicelli_pasta",
       {{"Vermicelli & pasta",
         "Pasta",
         "Vermicelli",
         "Noodles & pasta",
         "Seviyan"},
        {"Vermicelli", "Pasta"}}},
      {"hair_care",
       {{"Hair care", "Hair oil", "Personal care", "Haircare", "Hair products"},
        {"Hair Oil"}}},
      {"soaps_bath",
       {{"Soaps & bath", "Soap", "Personal care", "Bath & body", "Toiletries"},
        {"Soap"}}},
      {"oral_care",
       {{"Oral care",
         "Toothpaste",
         "Personal care",
         "Dental care",
         "Toiletries"},
        {"Toothpaste"}}},
      {"skin_care",
       {{"Skin care",
         "Skincare",
         "Personal care",
         "Beauty",
         "Creams & lotions"},
        {"Cream"}}},
      {"cleaning",
       {{"Cleaning",
         "Household",
         "Cleaning supplies",
         "Cleaners",
         "Household cleaning"},
        {"Cleaner"}}},
      {"laundry",
       {{"Laundry", "Detergent", "Household", "Laundry care", "Detergents"},
        {"Detergent"}}},
      {"puja_items",
       {{"Puja items",
         "Pooja items",
         "Religious items",
         "Incense",
         "Puja supplies"},
        {"Agarbatti", "Incense"}}},
      {"canned_vegetables",
       {{"Canned vegetables & beans",
         "Canned goods",
         "Canned vegetables",
         "Tinned food",
         "Canned beans"},
        {"Canned Beans", "Canned Vegetables"}}},
      {"canned_sweets",
       {{"Canned sweets",
         "Canned goods",
         "Sweets",
         "Canned desserts",
         "Tinned sweets"},
        {"Sweets"}}},
      {"canned_fruit",
       {{"Mango pulp & canned fruit",
         "Canned fruit",
         "Mango pulp",
         "Canned goods",
         "Fruit pulp"},
        {"Pulp", "Mango Pulp"}}},
  };
  return *table;
}

std::string Lower(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string Upper(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

// "fresh herbs & leaves" → "Fresh Herbs & Leaves".
std::string TitleCase(std::string s) {
  bool start = true;
  for (char& c : s) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (std::isalpha(u)) {
      c = static_cast<char>(start ? std::toupper(u) : std::tolower(u));
      start = false;
    } else {
      start = c == ' ' || c == '-' || c == '/';
    }
  }
  return s;
}

std::string ReplaceAll(std::string s,
                       std::string_view from,
                       std::string_view to) {
  size_t at = 0;
  while ((at = s.find(from, at)) != std::string::npos) {
    s.replace(at, from.size(), to);
    at += to.size();
  }
  return s;
}

// Toggles the plural of the last word ("Mixes" ↔ "Mix", "Pulses" → "Pulse",
// "Curry" → "Curries").
std::string TogglePlural(std::string s) {
  if (s.empty() || !std::isalpha(static_cast<unsigned char>(s.back())))
    return s;
  const std::string l = Lower(s);
  auto ends = [&](std::string_view e) { return l.ends_with(e); };
  if (ends("ies") && l.size() > 4) return s.substr(0, s.size() - 3) + "y";
  if (ends("xes") || ends("ches") || ends("shes") || ends("sses"))
    return s.substr(0, s.size() - 2);
  if (ends("s") && !ends("ss") && l.size() > 3)
    return s.substr(0, s.size() - 1);
  if (ends("x") || ends("ch") || ends("sh") || ends("ss")) return s + "es";
  if (ends("y") && l.size() > 1 &&
      std::string_view("aeiou").find(l[l.size() - 2]) == std::string::npos)
    return s.substr(0, s.size() - 1) + "ies";
  return s + "s";
}

// "frozen_snacks" → "Frozen snacks".
std::string WordsOf(std::string_view id) {
  std::string s = ReplaceAll(std::string(id), "_", " ");
  if (!s.empty())
    s[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  return s;
}

}  // namespace

std::vector<std::string> CategorySpellings(std::string_view category_id) {
  const auto& table = Table();
  if (auto it = table.find(category_id); it != table.end())
    return it->second.spellings;
  const std::string base = WordsOf(category_id);
  return {base, TitleCase(base), TogglePlural(base)};
}

std::string SpellCategory(std::string_view category_id, Rng& rng) {
  const std::vector<std::string> spellings = CategorySpellings(category_id);
  // The display name half the time, else a synonym.
  std::string s = rng.Bernoulli(0.5)
                      ? spellings.front()
                      : spellings[static_cast<size_t>(rng.UniformInt(
                            0, static_cast<int64_t>(spellings.size()) - 1))];
  if (rng.Bernoulli(0.3)) {
    s = s.find(" & ") != std::string::npos ? ReplaceAll(s, " & ", " and ")
                                           : ReplaceAll(s, " and ", " & ");
  }
  if (rng.Bernoulli(0.15)) s = TogglePlural(s);
  const double c = rng.Uniform();
  if (c < 0.2) {
    s = Lower(s);
  } else if (c < 0.45) {
    s = TitleCase(s);
  } else if (c < 0.5) {
    s = Upper(s);
  }
  return s;
}

std::string GenericProductWord(std::string_view category_id, Rng& rng) {
  const auto& table = Table();
  if (auto it = table.find(category_id); it != table.end()) {
    const auto& words = it->second.generic_words;
    return words[static_cast<size_t>(
        rng.UniformInt(0, static_cast<int64_t>(words.size()) - 1))];
  }
  return TitleCase(WordsOf(category_id));
}

std::string SpellPackaging(scenes::Packaging packaging, Rng& rng) {
  using P = scenes::Packaging;
  std::vector<std::string> words;
  switch (packaging) {
    case P::kBag:
      words = {"bag", "bag", "packet", "sack", "Bag"};
      break;
    case P::kBox:
      words = {"box", "box", "carton", "Box", "pack"};
      break;
    case P::kJar:
      words = {"jar", "jar", "glass jar", "Jar", "tub"};
      break;
    case P::kCan:
      words = {"can", "can", "tin", "Can", "tin can"};
      break;
    case P::kBottle:
      words = {"bottle", "bottle", "Bottle", "plastic bottle"};
      break;
    case P::kPouch:
      words = {"pouch", "pouch", "packet", "bag", "Pouch", "sachet"};
      break;
    case P::kTray:
      words = {"tray", "tray", "clamshell", "Tray", "punnet"};
      break;
    case P::kLoose:
      words = {"loose", "loose", "none", "bulk", "unpackaged"};
      break;
  }
  return words[static_cast<size_t>(
      rng.UniformInt(0, static_cast<int64_t>(words.size()) - 1))];
}

}  // namespace gist::generators::internal
